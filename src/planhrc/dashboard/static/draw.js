// Drawing: the table and the object as SVG at true scale (1 unit = 1 mm), from the model alone.
import { linkCorners, goalAngles, contacts, folds } from "./model.js";

const r1 = (v) => Math.round(v * 10) / 10;
const pt = ([x, y]) => `${r1(x * 1000)},${r1(-y * 1000)}`;
const esc = (t) => String(t).replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);

// The view: a square around the object's reach from its first pose, fixed for the whole run.
export function viewBox(object, base) {
  const reach = object.lengths.reduce((a, b) => a + b, 0);
  const cx = base[0] + reach / 2, cy = base[1];
  const half = Math.max(0.3, reach * 0.62);
  return [(cx - half) * 1000, -(cy + half) * 1000, 2 * half * 1000, 2 * half * 1000].map(r1);
}

function chain(object, base, angles, cls, extra = () => ["", ""]) {
  return linkCorners(object, base, angles)
    .map((c, i) => {
      const [more, attrs] = extra(i + 1);
      return `<polygon class="${cls}${more ? " " + more : ""}" data-link="${i + 1}" data-angle="${r1(angles[i])}" points="${c.map(pt).join(" ")}"${attrs}/>`;
    })
    .join("");
}

function armOf(s, link) {
  const a = s.live && s.live.activity;
  if (a) {
    if (a.held === link) return ["held", a.hold_arm];
    if (a.moving === link) return ["moving", a.move_arm];
    return null;
  }
  const e = s.executing;
  if (e && e.held === link) return ["held", null];
  if (e && e.moving === link) return ["moving", null];
  return null;
}

// The whole scene as SVG markup; ``live: false`` draws from trace events only (replayable).
export function renderScene(s, { live = true, drag = null } = {}) {
  const meta = s.meta;
  if (!meta || !meta.object || !s.angles) return `<svg class="scene" viewBox="0 0 100 100"><text x="50" y="50" text-anchor="middle" class="empty">waiting for the first reading…</text></svg>`;
  const obj = meta.object;
  const useLive = live && s.live && s.live.angles;
  const angles = useLive ? s.live.angles : s.angles;
  const base = useLive ? s.live.base : s.base;
  const vb = viewBox(obj, meta.object.base);
  const out = [`<svg class="scene" xmlns="http://www.w3.org/2000/svg" viewBox="${vb.join(" ")}" data-t="${r1(s.t)}">`];
  out.push(`<rect class="table" x="${vb[0]}" y="${vb[1]}" width="${vb[2]}" height="${vb[3]}"/>`);
  const step = 100;
  for (let x = Math.ceil(vb[0] / step) * step; x < vb[0] + vb[2]; x += step) out.push(`<line class="grid" x1="${x}" y1="${vb[1]}" x2="${x}" y2="${vb[1] + vb[3]}"/>`);
  for (let y = Math.ceil(vb[1] / step) * step; y < vb[1] + vb[3]; y += step) out.push(`<line class="grid" x1="${vb[0]}" y1="${y}" x2="${vb[0] + vb[2]}" y2="${y}"/>`);
  const sx = vb[0] + vb[2] * 0.04, sy = vb[1] + vb[3] * 0.96;
  out.push(`<g class="scalebar"><line x1="${sx}" y1="${sy}" x2="${sx + 100}" y2="${sy}"/><text x="${sx + 50}" y="${sy - 8}" text-anchor="middle">10 cm</text></g>`);
  const ghost = goalAngles(s.goal, angles);
  if (ghost) out.push(`<g class="goal" data-angles="${ghost.map(r1).join(",")}">${chain(obj, base, ghost, "ghost")}</g>`);
  if (s.executing && s.expected.length) {
    const next = s.expected[Math.min(s.expected.length - 1, s.executing.first + s.executing.count)];
    out.push(`<g class="next" data-angles="${next.map(r1).join(",")}">${chain(obj, base, next, "expected")}</g>`);
  }
  out.push(`<g class="object">`);
  out.push(chain(obj, base, angles, "link", (k) => {
    const role = armOf(s, k), doubt = s.uncertain[k];
    const cls = [role ? `${role[0]} arm-${role[1] || "unknown"}` : "", doubt ? "uncertain" : ""].join(" ").trim();
    return [cls, doubt ? ` data-doubt="${esc(doubt)}"` : ""];
  }));
  const rects = linkCorners(obj, base, angles);
  rects.forEach((c, i) => {
    const k = i + 1;
    const cx = (c[0][0] + c[2][0]) / 2, cy = (c[0][1] + c[2][1]) / 2, side = obj.widths[i] * 0.8;
    const a = -angles[i];
    out.push(`<g class="marker" transform="translate(${r1(cx * 1000)},${r1(-cy * 1000)}) rotate(${r1(a)})"><rect x="${r1(-side * 500)}" y="${r1(-side * 500)}" width="${r1(side * 1000)}" height="${r1(side * 1000)}"/><text class="marker-id" y="${r1(side * 180)}" text-anchor="middle">${obj.markers[i]}</text></g>`);
    const lx = c[0][0] + (c[1][0] - c[0][0]) * 0.2, ly = c[0][1] + (c[1][1] - c[0][1]) * 0.2;
    const mx = (c[0][0] + c[3][0]) / 2 + (lx - c[0][0]), my = (c[0][1] + c[3][1]) / 2 + (ly - c[0][1]);
    out.push(`<text class="link-no" x="${r1(mx * 1000)}" y="${r1(-my * 1000)}" dy="4" text-anchor="middle">l${k}</text>`);
    if (s.uncertain[k]) out.push(`<text class="doubt" x="${r1(cx * 1000)}" y="${r1(-cy * 1000 - 22)}" text-anchor="middle">?</text>`);
  });
  let [jx, jy] = base;
  out.push(`<circle class="joint base" cx="${r1(jx * 1000)}" cy="${r1(-jy * 1000)}" r="6"/>`);
  angles.forEach((a, i) => {
    jx += obj.lengths[i] * Math.cos((a * Math.PI) / 180);
    jy += obj.lengths[i] * Math.sin((a * Math.PI) / 180);
    out.push(`<circle class="handle" data-link="${i + 1}" cx="${r1(jx * 1000)}" cy="${r1(-jy * 1000)}" r="9"/>`);
  });
  out.push(`</g>`);
  for (const [i, j, x, y] of contacts(obj, base, angles)) {
    out.push(`<g class="contact" data-links="${i},${j}"><circle cx="${r1(x * 1000)}" cy="${r1(-y * 1000)}" r="14"/><text x="${r1(x * 1000)}" y="${r1(-y * 1000)}" dy="5" text-anchor="middle">!</text></g>`);
  }
  const joints = [base];
  angles.forEach((a, i) => {
    const [x, y] = joints[i];
    joints.push([x + obj.lengths[i] * Math.cos((a * Math.PI) / 180), y + obj.lengths[i] * Math.sin((a * Math.PI) / 180)]);
  });
  for (const k of folds(obj, angles)) {
    const [x, y] = joints[k - 1];
    out.push(`<circle class="fold" data-joint="${k}" cx="${r1(x * 1000)}" cy="${r1(-y * 1000)}" r="16"/>`);
  }
  if (drag) out.push(`<g class="dragging">${chain(obj, drag.base, drag.angles, "preview")}</g>`);
  out.push(`</svg>`);
  return out.join("");
}

// The plan as a list of merged motions, the current one marked.
export function renderPlan(s) {
  if (!s.plan.length) return `<li class="none">no plan in force</li>`;
  const groups = [];
  s.plan.forEach((r, i) => {
    const g = groups[groups.length - 1];
    if (g && g.r.joint === r.joint && g.r.direction === r.direction && g.r.moving === r.moving) g.last = i;
    else groups.push({ first: i, last: i, r });
  });
  const e = s.executing;
  return groups.map((g) => {
    const cur = e && e.first <= g.last && e.first + e.count - 1 >= g.first;
    const done = e ? g.last < e.first : false;
    const steps = g.first === g.last ? `a${g.first + 1}` : `a${g.first + 1}–a${g.last + 1}`;
    const times = g.last > g.first ? ` ×${g.last - g.first + 1}` : "";
    return `<li class="${cur ? "current" : done ? "done" : ""}" data-first="${g.first + 1}" data-last="${g.last + 1}">${steps}: j${g.r.joint} ${g.r.direction}${g.r.moving === "upstream" ? " upstream" : ""}${times}</li>`;
  }).join("");
}

export function renderLog(s, limit = 200) {
  return s.log.slice(-limit).reverse().map((e) =>
    `<li class="k-${esc(e.kind)}" data-seq="${e.seq}" data-kind="${esc(e.kind)}"><span class="t">t=${e.t.toFixed(1)}</span> <b>${esc(e.kind)}${e.step ? " a" + e.step : ""}</b>${e.count > 1 ? ` <span class="times">×${e.count}</span>` : ""}: ${esc(e.text)}</li>`).join("");
}

export function renderCounters(s, lost) {
  const c = s.counters;
  const mean = c.decisions ? c.wallSum / c.decisions : 0;
  const rows = [["decisions", c.decisions], ["replans", c.replans], ["resumes", c.resumes],
    ["restores", c.restores], ["human events", c.human], ["waits", c.waits],
    ["ms per decision", `${mean.toFixed(2)} mean · ${c.wallLast.toFixed(2)} last · ${c.wallMax.toFixed(1)} max`]];
  if (lost !== null) rows.push(["events lost", lost]);
  return rows.map(([k, v]) => `<tr data-counter="${esc(k)}"><th>${esc(k)}</th><td>${esc(v)}</td></tr>`).join("");
}
