// Wiring: the live stream or a replayed trace into the model, the model onto the page, controls.
import { initialState, reduce, overlay, linkCorners } from "./model.js";
import { renderScene, renderPlan, renderLog, renderCounters } from "./draw.js";

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.hash.slice(1)).get("token");
const page = { mode: null, state: initialState(), events: [], frames: new Map(), lost: 0,
               gaps: [], replay: null, drag: null, cameraShown: null, cameraAt: 0 };
window.planhrc = page;  // for people poking at the console, and for the browser tests

let pending = false;
function schedule() {
  if (pending) return;
  pending = true;
  requestAnimationFrame(() => { pending = false; paint(); });
}

function paint() {
  const s = page.state;
  $("scene").innerHTML = renderScene(s, { live: page.mode !== "replay", drag: page.drag });
  $("plan").innerHTML = renderPlan(s);
  $("log").innerHTML = renderLog(s);
  $("counters").innerHTML = renderCounters(s, page.mode === "replay" ? null : page.lost);
  const now = s.live && typeof s.live.t === "number" ? Math.max(s.t, s.live.t) : s.t;
  $("clock").textContent = `t = ${now.toFixed(1)} s`;
  $("name").textContent = s.meta ? s.meta.name : "";
  const live = s.live;
  const paused = s.paused || (live && live.paused);
  const status = s.error ? `error: ${s.error}` : s.ended ? `ended: ${s.ended}` : paused ? "paused" : (s.executing || (live && live.activity)) ? "robot moving" : "running";
  $("status").textContent = page.mode === "replay" ? `replay: ${page.replay ? page.replay.name : ""}` : status;
  $("status").className = "badge" + (paused && page.mode !== "replay" ? " paused" : "");
  const help = live && live.help;
  $("help").hidden = !help;
  $("help").textContent = help ? `robot asks: ${help}` : "";
  const m = s.motion;
  $("motion").textContent = m ? `last motion: j${m.joint} ${m.status}, ${m.done}/${m.steps} steps` + (m.arms.length ? ` (${m.arms.map((a) => `${a.behaviour} l${a.link} ${a.arm || "fixture"}`).join(", ")})` : "") + (m.reason ? `; ${m.reason}` : "") : "";
  if (live && live.camera && live.camera !== page.cameraShown && performance.now() - page.cameraAt > 400) {
    page.cameraShown = live.camera;
    page.cameraAt = performance.now();
    $("camera").src = `/api/camera.png?n=${live.camera}`;
    $("camera").hidden = false;
    $("camera-note").textContent = `frame ${live.camera}; markers outlined, doubts in red`;
  }
}

function accept(ev) {
  if (ev.seq !== page.state.lastSeq + 1) {
    page.gaps.push([page.state.lastSeq, ev.seq]);
    page.lost += Math.max(0, ev.seq - page.state.lastSeq - 1);
  }
  page.events.push(ev);
  if (page.events.length > 5000) page.events.splice(0, 1000);  // the recent ones, for the console
  reduce(page.state, ev);
  if (ev.event === "decision") {
    page.frames.set(ev.seq, renderScene(page.state, { live: false }));
    if (page.frames.size > 600) page.frames.delete(page.frames.keys().next().value);
  }
  schedule();
}

function startLive() {
  const source = new EventSource("/api/events");
  source.onmessage = (msg) => {
    const ev = JSON.parse(msg.data);
    if (ev.seq <= page.state.lastSeq) return;  // a reconnection's overlap
    accept(ev);
  };
  source.addEventListener("tick", (msg) => { overlay(page.state, JSON.parse(msg.data)); schedule(); });
  source.onerror = () => { $("status").textContent = "connection lost; reconnecting…"; };
  page.source = source;
}

// Replay: the same reduction over a trace's first k events; checkpoints keep scrubbing quick.
function openReplay(name, events) {
  page.mode = "replay";
  if (page.source) page.source.close();
  page.replay = { name, events, checkpoints: new Map() };
  $("mode").textContent = "replay";
  $("replay-bar").hidden = false;
  $("camera").hidden = true;
  $("camera-note").textContent = "a trace keeps no camera frames";
  const scrub = $("scrub");
  scrub.max = String(events.length);
  scrub.value = String(events.length);
  showAt(events.length);
}

function clone(s) { return structuredClone(s); }

function stateAt(k) {
  const r = page.replay, every = 200;
  let start = 0, s = initialState();
  for (let c = Math.floor(k / every) * every; c > 0; c -= every) {
    if (r.checkpoints.has(c)) { start = c; s = clone(r.checkpoints.get(c)); break; }
  }
  for (let i = start; i < k; i++) {
    reduce(s, r.events[i]);
    if ((i + 1) % every === 0 && !r.checkpoints.has(i + 1)) r.checkpoints.set(i + 1, clone(s));
  }
  return s;
}

function showAt(k) {
  page.state = stateAt(k);
  const ev = page.replay.events[k - 1];
  $("scrub-label").textContent = `event ${k}/${page.replay.events.length}` + (ev && typeof ev.t === "number" ? `, t = ${ev.t.toFixed(1)} s` : "");
  paint();
}
page.renderAt = (k) => { showAt(k); return renderScene(page.state, { live: false }); };
page.seqOfDecisions = () => page.replay.events.filter((e) => e.event === "decision").map((e) => e.seq);

async function loadServerTrace(name) {
  const res = await fetch(`/api/trace?name=${encodeURIComponent(name)}`);
  const body = await res.json();
  if (!res.ok) { $("replay-error").textContent = body.error; return; }
  $("replay-error").textContent = "";
  openReplay(body.name, body.events);
}

function parseLocal(name, text) {
  const events = [];
  for (const [i, line] of text.split("\n").entries()) {
    if (!line.trim()) continue;
    let ev;
    try { ev = JSON.parse(line); } catch { throw new Error(`line ${i + 1} is not JSON`); }
    if (typeof ev !== "object" || typeof ev.event !== "string") throw new Error(`line ${i + 1} is not a trace event`);
    events.push({ ...ev, seq: events.length + 1 });
  }
  if (!events.length) throw new Error("the trace is empty");
  return events;
}

async function post(path, body) {
  const res = await fetch(path, {
    method: "POST",
    headers: { "Content-Type": "application/json", ...(token ? { Authorization: `Bearer ${token}` } : {}) },
    body: JSON.stringify(body || {}),
  });
  let data = {};
  try { data = await res.json(); } catch { data = { error: `HTTP ${res.status}` }; }
  return { ok: res.ok, status: res.status, data };
}

function wireControls(session) {
  const canControl = Boolean(token) && session.mode !== "replay";
  $("access").textContent = session.mode === "replay" ? "replay" : canControl ? "control" : "view only";
  $("view-only").hidden = canControl || session.mode === "replay";
  for (const el of document.querySelectorAll("#controls button, #controls input, #controls select")) el.disabled = !canControl;
  $("drag-note").hidden = !(canControl && session.simulation);
  $("controls").hidden = session.mode === "replay";
  $("pause").onclick = async () => { const r = await post("/api/pause"); $("control-msg").textContent = r.ok ? (r.data.result ? "pausing after this motion" : "already paused") : r.data.error; };
  $("resume").onclick = async () => { const r = await post("/api/resume"); $("control-msg").textContent = r.ok ? (r.data.result ? "resumed" : "not paused") : r.data.error; };
  $("goal-form").onsubmit = async (e) => {
    e.preventDefault();
    const r = await post("/api/goal", { goal: $("goal-input").value, frame: $("goal-frame").value });
    $("goal-error").textContent = r.ok ? "" : r.data.error;
    $("control-msg").textContent = r.ok ? `goal queued: ${r.data.result}` : "";
  };
  if (canControl && session.simulation) wireDrag();
}

function svgPoint(svg, ev) {
  const p = svg.createSVGPoint();
  p.x = ev.clientX; p.y = ev.clientY;
  const q = p.matrixTransform(svg.getScreenCTM().inverse());
  return [q.x / 1000, -q.y / 1000];
}

// Dragging link k's far end turns joint jk (the links after it follow), snapped to O's step.
function wireDrag() {
  const scene = $("scene");
  scene.addEventListener("pointerdown", (ev) => {
    const handle = ev.target.closest("circle.handle");
    const s = page.state;
    if (!handle || !s.meta || !s.angles) return;
    const k = Number(handle.dataset.link);
    const angles = (s.live && s.live.angles ? s.live.angles : s.angles).slice();
    const base = (s.live && s.live.base ? s.live.base : s.base).slice();
    const o = s.meta.object.orientations;
    const step = Math.min(...o.map((a, i) => ((o[(i + 1) % o.length] - a) % 360 + 360) % 360 || 360));
    const pivot = linkCorners(s.meta.object, base, angles)[k - 1];
    const px = (pivot[0][0] + pivot[3][0]) / 2, py = (pivot[0][1] + pivot[3][1]) / 2;
    page.drag = { k, base, start: angles, angles, px, py, step, delta: 0 };
    scene.setPointerCapture(ev.pointerId);
    ev.preventDefault();
  });
  scene.addEventListener("pointermove", (ev) => {
    const d = page.drag;
    if (!d) return;
    const [x, y] = svgPoint(scene.querySelector("svg"), ev);
    const a = (Math.atan2(y - d.py, x - d.px) * 180) / Math.PI;
    const raw = ((a - d.start[d.k - 1] + 540) % 360) - 180;
    d.delta = Math.round(raw / d.step) * d.step;
    d.angles = d.start.map((v, i) => (i >= d.k - 1 ? (v + d.delta + 360) % 360 : v));
    schedule();
  });
  const finish = async () => {
    const d = page.drag;
    page.drag = null;
    schedule();
    if (!d || !d.delta) return;
    const r = await post("/api/human", { joint: d.k, degrees: d.delta });
    $("control-msg").textContent = r.ok ? `human: ${r.data.result}` : r.data.error;
  };
  scene.addEventListener("pointerup", finish);
  scene.addEventListener("pointercancel", finish);
}

async function main() {
  const session = await (await fetch("/api/session")).json();
  page.mode = session.mode;
  $("mode").textContent = session.mode;
  wireControls(session);
  $("replay-open").hidden = !session.traces;
  if (session.traces) {
    const list = await (await fetch("/api/traces")).json();
    for (const name of list.traces || []) {
      const opt = document.createElement("option");
      opt.value = name; opt.textContent = name;
      $("traces").append(opt);
    }
    $("traces").onchange = () => { if ($("traces").value) loadServerTrace($("traces").value); };
  }
  $("trace-file").onchange = async () => {
    const f = $("trace-file").files[0];
    if (!f) return;
    try { openReplay(f.name, parseLocal(f.name, await f.text())); $("replay-error").textContent = ""; }
    catch (err) { $("replay-error").textContent = `${f.name}: ${err.message}`; }
  };
  $("scrub").oninput = () => showAt(Number($("scrub").value));
  $("play").onclick = () => {
    if (page.playing) { clearInterval(page.playing); page.playing = null; $("play").textContent = "▶"; return; }
    $("play").textContent = "❚❚";
    page.playing = setInterval(() => {
      const s = $("scrub"), k = Number(s.value) + 1;
      if (k > Number(s.max)) { clearInterval(page.playing); page.playing = null; $("play").textContent = "▶"; return; }
      s.value = String(k); showAt(k);
    }, 60);
  };
  if (session.mode === "replay") {
    if (session.replay) await loadServerTrace(session.replay);
    else paint();
  } else {
    $("replay-open").hidden = !session.traces;
    startLive();
  }
  page.ready = true;
}

main();
