// The page's model: a pure reduction of trace events into what is drawn. The live stream and
// a replayed trace go through this same code, so a replayed frame is the frame seen live.

export const KINDS_SHOWN = ["plan", "execute", "resume", "replan", "wait", "goal_reached", "monitor", "restore"];

export function initialState() {
  return {
    meta: null, base: null, angles: null, uncertain: {}, perceived: null, goal: null,
    plan: [], expected: [], planSeq: null, executing: null, motion: null,
    log: [], t: 0, paused: false, ended: null, error: null, lastSeq: 0, live: null,
    counters: { decisions: 0, plans: 0, replans: 0, resumes: 0, restores: 0, waits: 0,
                human: 0, wallSum: 0, wallMax: 0, wallLast: 0 },
  };
}

const mod = (a, n) => ((a % n) + n) % n;

export function nearestIndex(orientations, angle) {
  let best = 0, gap = Infinity;
  orientations.forEach((o, i) => {
    const d = Math.abs(mod(angle - o + 180, 360) - 180);
    if (d < gap) { gap = d; best = i; }
  });
  return best;
}

// Relative angles of a configuration JSON: the codec's {frame, indices, degrees}, or the
// first trace format's {frame, angles} (a trace recorded before the one codec).
export function relativeAngles(config) {
  const deg = config.degrees || config.angles;
  if (config.frame === "relative") return deg.slice();
  return deg.map((a, i) => mod(a - (i ? deg[i - 1] : 0), 360));
}

export function absoluteFromRelative(rel) {
  let acc = 0;
  return rel.map((r) => (acc = mod(acc + r, 360)));
}

export function absoluteAngles(config) {
  return absoluteFromRelative(relativeAngles(config));
}

// The states a plan passes through (docs/spec.md §2.1): downstream about jk shifts θr_k by one step
// of O; upstream shifts θr_1 by the step and θr_k by its opposite. Returns absolute angles per state.
export function replayPlan(meta, config, plan) {
  const o = meta.object.orientations, n = o.length;
  let idx = relativeAngles(config).map((a) => nearestIndex(o, a));
  const states = [absoluteFromRelative(idx.map((i) => o[i]))];
  for (const r of plan) {
    const sign = r.direction === "clockwise" ? 1 : -1, k = r.joint - 1;
    idx = idx.slice();
    if (r.moving === "upstream") {
      idx[0] = mod(idx[0] + sign, n);
      idx[k] = mod(idx[k] - sign, n);
    } else {
      idx[k] = mod(idx[k] + sign, n);
    }
    states.push(absoluteFromRelative(idx.map((i) => o[i])));
  }
  return states;
}

const same = (a, b) => a.joint === b.joint && a.direction === b.direction && a.moving === b.moving;

// Consecutive equal steps, merged as the robot executes them (Section 3): [{first, count, r}].
export function mergeGroups(plan, from = 0) {
  const groups = [];
  for (let i = from; i < plan.length; i++) {
    const g = groups[groups.length - 1];
    if (g && same(g.r, plan[i])) g.count++;
    else groups.push({ first: i, count: 1, r: plan[i] });
  }
  return groups;
}

// Angles of a goal drawn over a pose: the goal's targets, the pose where the goal says "any".
export function goalAngles(goal, angles) {
  if (!goal || !angles) return null;
  if (goal.frame === "absolute") return goal.targets.map((t, i) => (t === null ? angles[i] : t));
  const rel = relativeAngles({ frame: "absolute", angles });
  return absoluteFromRelative(goal.targets.map((t, i) => (t === null ? rel[i] : t)));
}

function logEntry(s, entry) {
  const last = s.log[s.log.length - 1];
  if (last && last.kind === entry.kind && last.text === entry.text && entry.kind !== "human") {
    last.count++;
    last.t = entry.t;
    last.lastSeq = entry.seq;
  } else {
    s.log.push({ ...entry, count: 1, lastSeq: entry.seq });
    if (s.log.length > 400) s.log.shift();
  }
}

const linkOf = (issue) => { const m = /^l(\d+):/.exec(issue); return m ? Number(m[1]) : null; };

export function reduce(s, ev) {
  s.lastSeq = ev.seq ?? s.lastSeq;
  if (typeof ev.t === "number") s.t = Math.max(s.t, ev.t);
  switch (ev.event) {
    case "episode":
      s.meta = { name: ev.name, object: ev.object, initial: ev.initial };
      s.base = ev.object ? ev.object.base.slice() : [0, 0];
      s.goal = ev.goal_targets || null;
      break;
    case "perception": {
      const m = ev.measured || [];
      s.angles = m.map((a, i) => (a === null ? (s.angles ? s.angles[i] : 0) : a));
      s.uncertain = {};
      m.forEach((a, i) => { if (a === null) s.uncertain[i + 1] = "marker not seen"; });
      for (const issue of ev.issues || []) {
        if (issue && typeof issue === "object") { s.uncertain[issue.link] = issue.reason; continue; }
        const k = linkOf(issue);  // the first trace format: "l3: reason"
        if (k !== null) s.uncertain[k] = issue.slice(issue.indexOf(":") + 1).trim();
      }
      s.perceived = ev.configuration !== undefined ? ev.configuration : ev.state;
      s.live = null;
      break;
    }
    case "world":
      s.angles = ev.angles.slice();
      s.base = ev.base.slice();
      s.live = null;
      if (ev.actor.startsWith("human")) {
        s.counters.human++;
        logEntry(s, { seq: ev.seq, t: ev.t, kind: "human", text: `${ev.actor}: ${ev.what}` });
      }
      break;
    case "decision": {
      const c = s.counters;
      c.decisions++;
      c.wallSum += ev.wall_ms; c.wallLast = ev.wall_ms; c.wallMax = Math.max(c.wallMax, ev.wall_ms);
      if (ev.kind === "replan") c.replans++;
      if (ev.kind === "resume") c.resumes++;
      if (ev.kind === "restore") c.restores++;
      if (ev.kind === "plan") c.plans++;
      if (ev.kind === "wait") c.waits++;
      if (ev.plan && ev.plan.length && ev.state && s.meta && s.meta.object) {
        s.plan = ev.plan;
        s.expected = replayPlan(s.meta, ev.state, ev.plan);
        s.planSeq = ev.seq;
        s.executing = null;
      } else if (["plan", "replan", "restore"].includes(ev.kind) && !(ev.plan && ev.plan.length)) {
        s.plan = []; s.expected = []; s.executing = null;
      }
      if (["goal_reached", "monitor"].includes(ev.kind)) { s.plan = []; s.expected = []; s.executing = null; }
      if (ev.kind === "execute" && ev.step) {
        const j = ev.step - 1;
        const g = mergeGroups(s.plan, j)[0];
        const hm = /hold l(\d+), move l(\d+)/.exec(ev.reason);
        s.executing = { first: j, count: g ? g.count : 1,
                        held: hm ? Number(hm[1]) : null, moving: hm ? Number(hm[2]) : null };
      }
      logEntry(s, { seq: ev.seq, t: ev.t, kind: ev.kind, step: ev.step,
                    text: ev.reason, wall: ev.wall_ms });
      break;
    }
    case "motion":
      s.motion = { status: ev.status, steps: ev.steps, done: ev.steps_done, reason: ev.reason,
                   joint: ev.rotation.joint,
                   arms: (ev.behaviours || []).map((b) => ({ behaviour: b.behaviour, arm: b.arm, link: b.link, ok: b.ok })) };
      s.executing = null;
      break;
    case "goal":
      s.goal = { frame: ev.frame, targets: ev.targets, text: ev.text };
      logEntry(s, { seq: ev.seq, t: ev.t, kind: "goal", text: `new goal by the ${ev.by}: ${ev.text}` });
      break;
    case "operator":
      s.paused = ev.what === "pause";
      logEntry(s, { seq: ev.seq, t: ev.t, kind: "operator", text: `the operator: ${ev.what}` });
      break;
    case "end":
      s.ended = ev.reason;
      break;
    case "error":
      s.error = ev.reason;
      break;
    default:
      break;
  }
  return s;
}

// Live-only samples (the pose during a motion); dropped as soon as a trace event moves the pose.
export function overlay(s, tick) {
  s.live = tick;  // its time is shown, but kept apart: a frame depends on trace events only
  return s;
}

// Link rectangles in table metres: [[x, y] × 4] per link, from the base and absolute angles.
export function linkCorners(object, base, angles) {
  const out = [];
  let [x, y] = base;
  angles.forEach((a, i) => {
    const t = (a * Math.PI) / 180, L = object.lengths[i], w = object.widths[i] / 2;
    const ux = Math.cos(t), uy = Math.sin(t), nx = -uy * w, ny = ux * w;
    const x2 = x + L * ux, y2 = y + L * uy;
    out.push([[x + nx, y + ny], [x2 + nx, y2 + ny], [x2 - nx, y2 - ny], [x - nx, y - ny]]);
    x = x2; y = y2;
  });
  return out;
}

function separated(a, b) {
  for (const poly of [a, b]) {
    for (let i = 0; i < 4; i++) {
      const p = poly[i], q = poly[(i + 1) % 4];
      const nx = q[1] - p[1], ny = p[0] - q[0], len = Math.hypot(nx, ny) || 1;
      const proj = (pts) => pts.map(([x, y]) => (x * nx + y * ny) / len);
      const pa = proj(a), pb = proj(b);
      if (Math.max(...pa) <= Math.min(...pb) + 0.001 || Math.max(...pb) <= Math.min(...pa) + 0.001) return true;
    }
  }
  return false;
}

// Joints folded flat back (|θr_k| = 180°, docs/spec.md §8.2): j1 only when anchored. [k, ...].
export function folds(object, angles) {
  const out = [];
  angles.forEach((a, i) => {
    const rel = i ? a - angles[i - 1] : a;
    const folded = Math.abs(mod(rel + 180, 360) - 180);
    if ((i > 0 || object.anchored) && folded >= 180 - 1e-6) out.push(i + 1);
  });
  return out;
}

// Non-adjacent links that overlap (docs/spec.md §8.1; touching within 1 mm is no contact):
// [[i, j, x, y]].
export function contacts(object, base, angles) {
  const rects = linkCorners(object, base, angles), out = [];
  for (let i = 0; i < rects.length; i++) {
    for (let j = i + 2; j < rects.length; j++) {
      if (!separated(rects[i], rects[j])) {
        const c = (r) => [(r[0][0] + r[2][0]) / 2, (r[0][1] + r[2][1]) / 2];
        const [a, b] = [c(rects[i]), c(rects[j])];
        out.push([i + 1, j + 1, (a[0] + b[0]) / 2, (a[1] + b[1]) / 2]);
      }
    }
  }
  return out;
}
