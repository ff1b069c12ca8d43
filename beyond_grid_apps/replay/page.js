
"use strict";
(function () {
const D = JSON.parse(document.getElementById("data").textContent);
const FLOOR = "rgb(238,236,228)", WALL = "rgb(70,72,80)", CHANGED = "rgb(196,214,170)";
const TEXT = "rgb(20,20,24)", TRAIL = "rgb(90,120,220)", BANNER = 22;
const ALPHA = {};
for (let k = 0; k < D.alphabet.length; k++) ALPHA[D.alphabet.charCodeAt(k)] = k - D.zero;
const PALETTE = ["#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#b07aa1", "#76b7b2", "#edc948",
  "#9c755f", "#ff9da7", "#bab0ac", "#1f5f8b", "#8cd17d"];
const $ = (id) => document.getElementById(id);

function unpack(s) {
  const out = [];
  let v = 0, i = 0;
  while (i < s.length) {
    if (s[i] === "!") {
      const j = s.indexOf("!", i + 1), body = s.slice(i + 1, j), n = parseInt(body.slice(1), 10);
      if (body[0] === "a") { v = n; out.push(v); } else { for (let k = 0; k < n; k++) out.push(v); }
      i = j + 1;
    } else { v += ALPHA[s.charCodeAt(i)]; out.push(v); i++; }
  }
  return out;
}
// the value of a run-length list [[frame, value], ...] at frame f (undefined before the first)
function at(runs, f) {
  let lo = 0, hi = runs.length - 1, got;
  while (lo <= hi) {
    const mid = (lo + hi) >> 1;
    if (runs[mid][0] <= f) { got = runs[mid][1]; lo = mid + 1; } else hi = mid - 1;
  }
  return got;
}
function fmt(v) { return Number.isInteger(v) ? String(v) : v.toFixed(1); }
function rgb(hex, d) {
  const n = parseInt(hex.slice(1), 16), c = [(n >> 16) & 255, (n >> 8) & 255, n & 255];
  return "rgb(" + c.map((x) => Math.max(0, x - d)).join(",") + ")";
}

const W = D.W, H = D.H;
const scale = Math.max(8, Math.min(48, 520 / Math.max(W, H)));
const cw = Math.round(W * scale), ch = Math.round(H * scale) + BANNER;
const dpr = window.devicePixelRatio || 1;
const arena = $("arena"), ctx = arena.getContext("2d");
arena.width = cw * dpr; arena.height = ch * dpr; arena.style.width = cw + "px"; arena.style.height = ch + "px";
ctx.scale(dpr, dpr);
const tl = $("timeline"), tctx = tl.getContext("2d");
const tw = Math.max(cw, 420), th = 84;
tl.width = tw * dpr; tl.height = th * dpr; tl.style.width = tw + "px"; tl.style.height = th + "px";
tctx.scale(dpr, dpr);
const px = (x, y) => [(x + W / 2) * scale, BANNER + (H / 2 - y) * scale];

let E = null, frame = 0, playing = false, speed = 1, agent = null, hover = null, focusId = null;

function load(k) {
  const ep = D.episodes[k];
  E = { ep: ep, k: k, N: ep.frames, tracks: [], agents: ep.agents, score: new Float64Array(ep.frames + 1) };
  for (const t of ep.tracks) {
    E.tracks.push({ id: t.id, t: t.t, f0: t.f0, f1: t.f1, x: unpack(t.x), y: unpack(t.y), a: unpack(t.a),
                    hd: t.hd || null, eq: t.eq || null });
  }
  let s = 0;
  for (let f = 1; f <= ep.frames; f++) { s += at(ep.rewards, f); E.score[f] = s; }
  E.solid = ep.solid;
  E.gh = ep.solid.length; E.gw = E.gh ? ep.solid[0].length : 0;
  E.mask = null; E.maskFrame = -1; E.tileAt = 0;
  E.lo = Math.min(0, ...E.score); E.hi = Math.max(0, ...E.score);
  const sel = $("agent");
  sel.innerHTML = "";
  for (const a of E.agents) {
    const o = document.createElement("option");
    o.value = a.id; o.textContent = D.templates[a.t] ? D.templates[a.t].name + " #" + a.id : "#" + a.id;
    sel.appendChild(o);
  }
  agent = E.agents.length ? E.agents[0] : null;
  $("agentbar").style.display = E.agents.length ? "" : "none";
  $("scrub").max = E.N;
  $("summary").textContent = "seed " + ep.seed + ": score " + fmt(ep.score) + " in " + ep.frames + " frames (" +
    (ep.frames / D.fps).toFixed(1) + " s)";
  background();
  legend();
  seek(0);
}

let bg = null;
function background() {
  bg = document.createElement("canvas");
  bg.width = cw * dpr; bg.height = ch * dpr;
  const g = bg.getContext("2d");
  g.scale(dpr, dpr);
  g.fillStyle = FLOOR; g.fillRect(0, 0, cw, ch);
  g.fillStyle = WALL;
  for (let i = 0; i < E.gh; i++) for (let j = 0; j < E.gw; j++) if (E.solid[i][j] === "1") cell(g, i, j);
  g.fillStyle = "#fff"; g.fillRect(0, 0, cw, BANNER);
}
function cell(g, i, j) {
  const [x0, y0] = px(j - W / 2, i + 1 - H / 2), [x1, y1] = px(j + 1 - W / 2, i - H / 2);
  g.fillRect(x0, y0, x1 - x0, y1 - y0);
}
function tilesAt(f) {
  const ep = E.ep;
  if (E.mask === null || f < E.maskFrame) {
    E.mask = new Uint8Array(E.gw * E.gh);
    for (const k of ep.tiles0) E.mask[k] = 1;
    E.tileAt = 0; E.maskFrame = 0;
  }
  while (E.tileAt < ep.tiles.length && ep.tiles[E.tileAt][0] <= f) {
    const c = ep.tiles[E.tileAt++]; E.mask[c[1]] = c[2];
  }
  E.maskFrame = f;
  return E.mask;
}
function sample(t, f) {
  if (f < t.f0 || f > t.f1) return -1;
  return Math.min(Math.floor((f - t.f0) / D.every), t.x.length - 1);
}
function trackOf(id, f) { for (const t of E.tracks) if (t.id === id && f >= t.f0 && f <= t.f1) return t; return null; }

function draw() {
  const f = frame;
  ctx.drawImage(bg, 0, 0, cw, ch);
  const mask = tilesAt(f);
  ctx.fillStyle = CHANGED;
  for (let k = 0; k < mask.length; k++) if (mask[k]) cell(ctx, Math.floor(k / E.gw), k % E.gw);
  const q = D.quant;
  const followed = agent ? trackOf(agent.id, f) : null;
  for (const t of followed ? [followed] : []) {     // the selected object's path, as the PNG's
    const n = sample(t, f);
    if (n < 1) continue;
    ctx.strokeStyle = TRAIL; ctx.lineWidth = 2; ctx.beginPath();
    for (let k = 0; k <= n; k++) { const p = px(t.x[k] / q, t.y[k] / q); k ? ctx.lineTo(...p) : ctx.moveTo(...p); }
    ctx.stroke();
  }
  const where = {};
  for (const t of E.tracks) {
    const n = sample(t, f);
    if (n < 0) continue;
    where[t.id] = [t.x[n] / q, t.y[n] / q, t];
  }
  for (const t of E.tracks) {
    const n = sample(t, f);
    if (n < 0 || (t.hd && at(t.hd, f) >= 0)) continue;
    object(t, t.x[n] / q, t.y[n] / q, t.a[n], f, where);
  }
  const ring = (id, colour, dash) => {
    const w = where[id];
    if (!w) return;
    const [cx, cy] = px(w[0], w[1]), r = D.templates[w[2].t].r * scale + 5;
    ctx.save(); ctx.strokeStyle = colour; ctx.lineWidth = 2; ctx.setLineDash(dash);
    ctx.beginPath(); ctx.arc(cx, cy, r, 0, 2 * Math.PI); ctx.stroke(); ctx.restore();
  };
  if (agent && E.agents.length > 1) ring(agent.id, "#222", [4, 3]);
  if (focusId !== null) ring(focusId, "#e0318a", []);
  ctx.fillStyle = TEXT; ctx.font = "11px sans-serif"; ctx.textBaseline = "top";
  ctx.fillText(D.game + "  seed " + E.ep.seed + "   score " + fmt(E.score[f]) + "   t " +
    (f / D.fps).toFixed(1).padStart(5) + "s", 6, 5);
}
function object(t, x, y, a, f, where) {
  const T = D.templates[t.t], col = T.color, s = scale, [cx, cy] = px(x, y), r = T.r * s;
  ctx.fillStyle = col; ctx.strokeStyle = rgb(col, 80); ctx.lineWidth = 1;
  if (T.box) {
    const [x0, y0] = px(x - T.sx / 2, y + T.sy / 2), [x1, y1] = px(x + T.sx / 2, y - T.sy / 2);
    ctx.fillRect(x0, y0, x1 - x0, y1 - y0); ctx.strokeRect(x0, y0, x1 - x0, y1 - y0);
  } else {
    ctx.beginPath(); ctx.arc(cx, cy, r, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
  if (T.moving) {
    const ang = 2 * Math.PI * (((a % D.turn) + D.turn) % D.turn) / D.turn;
    ctx.strokeStyle = TEXT; ctx.lineWidth = Math.max(2, Math.floor(s / 14));
    ctx.beginPath(); ctx.moveTo(cx, cy);
    ctx.lineTo(cx + Math.cos(ang) * r * 1.4, cy - Math.sin(ang) * r * 1.4); ctx.stroke();
  }
  const held = t.eq ? at(t.eq, f) : -1;
  if (held !== undefined && held >= 0 && where[held]) {
    const HT = D.templates[where[held][2].t], hr = Math.max(3, HT.r * s * 0.7);
    ctx.fillStyle = HT.color; ctx.strokeStyle = TEXT; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.arc(cx, cy, hr, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }
}

function timeline() {
  const N = Math.max(1, E.N), ep = E.ep, xs = (f) => 1 + (tw - 2) * f / N;
  tctx.fillStyle = "#fff"; tctx.fillRect(0, 0, tw, th);
  // reward events: frames whose reward differs from the usual one
  for (let k = 0; k < ep.rewards.length; k++) {
    const [f, r] = ep.rewards[k], end = k + 1 < ep.rewards.length ? ep.rewards[k + 1][0] : N + 1;
    if (r === ep.base) continue;
    tctx.fillStyle = r > ep.base ? "#2e9d3a" : "#d0453a";
    tctx.fillRect(xs(f - 1), 2, Math.max(1.5, xs(end - 1) - xs(f - 1)), 10);
  }
  for (const t of E.tracks) {          // policy-driven objects destroyed
    if (t.f1 >= E.N || !E.agents.some((a) => a.id === t.id)) continue;
    tctx.fillStyle = "#222"; tctx.beginPath();
    tctx.moveTo(xs(t.f1) - 4, 2); tctx.lineTo(xs(t.f1) + 4, 2); tctx.lineTo(xs(t.f1), 11); tctx.fill();
  }
  // the score over time
  const top = 16, h = 46, y = (v) => top + h - h * (v - E.lo) / (E.hi - E.lo || 1);
  tctx.strokeStyle = "#e4e4e4"; tctx.lineWidth = 1;
  tctx.beginPath(); tctx.moveTo(0, y(0)); tctx.lineTo(tw, y(0)); tctx.stroke();
  tctx.strokeStyle = "#333"; tctx.lineWidth = 1.5; tctx.beginPath();
  const stepF = Math.max(1, Math.floor(N / tw / 2));
  for (let f = 0; f <= E.N; f += stepF) f ? tctx.lineTo(xs(f), y(E.score[f])) : tctx.moveTo(xs(0), y(E.score[0]));
  tctx.lineTo(xs(E.N), y(E.score[E.N])); tctx.stroke();
  tctx.fillStyle = "#555"; tctx.font = "10px sans-serif"; tctx.textBaseline = "top";
  tctx.fillText("score " + fmt(E.hi === E.lo ? E.ep.score : E.hi), 4, top); tctx.textBaseline = "bottom";
  if (E.lo < 0) tctx.fillText(fmt(E.lo), 4, top + h);
  // which path through the program the selected object took, frame by frame
  if (agent) {
    const p = agent.path;
    for (let k = 0; k < p.length; k++) {
      const f = p[k][0], c = p[k][1], end = k + 1 < p.length ? p[k + 1][0] : E.N + 1;
      tctx.fillStyle = c < 0 ? "#eee" : PALETTE[c % PALETTE.length];
      tctx.fillRect(xs(f - 1), th - 16, Math.max(1, xs(end - 1) - xs(f - 1)), 12);
    }
  }
  tctx.strokeStyle = "#e0318a"; tctx.lineWidth = 2; tctx.beginPath();
  tctx.moveTo(xs(frame), 0); tctx.lineTo(xs(frame), th); tctx.stroke();
}

function describePath(c) {
  if (!D.combos[c].length) return "the program has no if";
  return D.combos[c].map(([k, took]) => "if " + (k + 1) + (took ? " then" : " else")).join(", ");
}
function legend() {
  const el = $("legend");
  el.innerHTML = "";
  const head = document.createElement("div");
  head.textContent = "Top: reward events (green above the usual per-frame reward, red below; \u25bc the object " +
    "destroyed). Middle: the score. Bottom: the branches the selected object took:";
  el.appendChild(head);
  if (!agent) return;
  const count = {};
  for (let k = 0; k < agent.path.length; k++) {
    const c = agent.path[k][1], end = k + 1 < agent.path.length ? agent.path[k + 1][0] : E.N + 1;
    count[c] = (count[c] || 0) + end - agent.path[k][0];
  }
  for (const c of Object.keys(count).map(Number).sort((a, b) => a - b)) {
    if (c < 0) continue;
    const row = document.createElement("div"), sw = document.createElement("span");
    sw.className = "sw"; sw.style.background = PALETTE[c % PALETTE.length];
    row.appendChild(sw);
    row.appendChild(document.createTextNode(" " + describePath(c) + "  (" +
      (100 * count[c] / Math.max(1, E.N)).toFixed(0) + "% of frames)"));
    el.appendChild(row);
  }
}

const prog = $("program");
const ifs = [];
for (let k = 0; k < D.ifs; k++) {
  ifs.push({ all: prog.querySelector('.if[data-if="' + k + '"]'),
             cond: prog.querySelector('.cond[data-if="' + k + '"]'),
             then: prog.querySelector('.br[data-if="' + k + '"][data-b="1"]'),
             els: prog.querySelector('.br[data-if="' + k + '"][data-b="0"]') });
}
function decision(f) {
  if (!agent) return null;
  const c = at(agent.path, f);
  return c === undefined || c < 0 ? null : D.combos[c];
}
function highlight() {
  const dec = decision(frame), seen = new Map();
  if (dec) for (const [k, took] of dec) seen.set(k, took);
  ifs.forEach((s, k) => {
    const took = seen.get(k), on = took !== undefined;
    s.all.classList.toggle("idle", !on);
    s.cond.classList.toggle("t", on && took === 1);
    s.cond.classList.toggle("f", on && took === 0);
    s.then.classList.toggle("on", on && took === 1);
    s.then.classList.toggle("off", on && took === 0);
    if (s.els) { s.els.classList.toggle("on", on && took === 0); s.els.classList.toggle("off", on && took === 1); }
  });
  const tb = document.querySelector("#reads tbody");
  tb.innerHTML = "";
  const row = (name, text) => {
    const tr = document.createElement("tr"), a = document.createElement("td"), b = document.createElement("td");
    a.textContent = name; b.textContent = text;
    tr.appendChild(a); tr.appendChild(b); tb.appendChild(tr);
  };
  for (const name of Object.keys(D.sensors)) row(name, readText(name, frame));
  for (let k = 0; k < D.ifs; k++) { const c = compared(k, frame); if (c) row("if " + (k + 1) + " (<)", c); }
  $("reads").style.display = tb.children.length ? "" : "none";
  for (const el of prog.querySelectorAll(".sensor")) {
    el.classList.toggle("unread", read(el.dataset.name, frame) === null);
  }
  $("action").textContent = agent && at(agent.move, frame) ? "action: " + at(agent.move, frame) : "";
}
function compared(k, f) {
  if (!agent || !agent.cmp || !agent.cmp[k]) return null;
  const v = at(agent.cmp[k], f);
  return v ? v[0] + " < " + v[1] + (v[0] < v[1] ? "  (true)" : "  (false)") : null;
}
function read(name, f) {
  if (!agent || !agent.reads[name]) return null;
  const v = at(agent.reads[name], f);
  return v === undefined ? null : v;
}
function value(name, v, f) {
  const t = D.sensors[name];
  if (t === "object") {
    if (v < 0) return "none";
    const tr = trackOf(v, f);
    return (tr ? D.templates[tr.t].name : "object") + " #" + v;
  }
  if (t === "list") return v === 0 ? "all" : "allVisible";
  if (t === "template") return v >= 0 && D.templates[v] ? D.templates[v].name : "none";
  if (Array.isArray(v)) return "(" + v.join(", ") + ")";
  return String(v);
}
function readText(name, f) {
  const v = read(name, f);
  return v === null ? "\u2014 (not read)" : value(name, v, f);
}

function seek(f) {
  frame = Math.max(0, Math.min(E.N, Math.round(f)));
  $("scrub").value = frame;
  $("clock").textContent = "frame " + frame + " / " + E.N + "   t " + (frame / D.fps).toFixed(2) + " s   score " +
    fmt(E.score[frame]) + (frame ? "" : "   (before the first decision)");
  document.body.dataset.frame = frame;
  draw(); timeline(); highlight(); tip();
}
let last = null, acc = 0;
function tick(ts) {
  if (!playing) { last = null; return; }
  if (last !== null) {
    acc += (ts - last) / 1000 * D.fps * speed;
    const n = Math.floor(acc);
    if (n > 0) { acc -= n; seek(frame + n); }
    if (frame >= E.N) { setPlaying(false); return; }
  }
  last = ts;
  requestAnimationFrame(tick);
}
function setPlaying(on) {
  if (on && frame >= E.N) seek(0);
  playing = on;
  $("play").innerHTML = on ? "&#10074;&#10074; pause" : "&#9654; play";
  document.body.dataset.playing = on ? "1" : "0";
  if (on) { acc = 0; last = null; requestAnimationFrame(tick); }
}

// hover: what the policy read, how often each branch ran
const tipEl = $("tip");
function tip() {
  if (!hover) { tipEl.hidden = true; focusId = null; return; }
  const el = hover.el;
  let text = "";
  if (el.classList.contains("sensor")) {
    const name = el.dataset.name, v = read(name, frame);
    text = name + " (" + D.sensors[name] + ") = " + readText(name, frame) + "  at frame " + frame;
    const nf = focusId;
    focusId = v !== null && D.sensors[name] === "object" && v >= 0 ? v : null;
    if (nf !== focusId) draw();
  } else {
    const k = Number(el.dataset.if), dec = decision(frame);
    const now = dec ? dec.find((d) => d[0] === k) : undefined;
    let yes = 0, no = 0;
    if (agent) for (let j = 0; j < agent.path.length; j++) {
      const c = agent.path[j][1], end = j + 1 < agent.path.length ? agent.path[j + 1][0] : E.N + 1;
      if (c < 0) continue;
      const d = D.combos[c].find((x) => x[0] === k);
      if (d) { if (d[1]) yes += end - agent.path[j][0]; else no += end - agent.path[j][0]; }
    }
    const c = compared(k, frame);
    text = "if " + (k + 1) + ": " + (now === undefined ? "not evaluated" : (c ? c.replace(/  \(.*/, " is ") : "") +
      (now[1] ? (c ? "true: " : "condition true, ") + "first branch" : (c ? "false: " : "condition false, ") +
      (ifs[k].els ? "else branch" : "no else (does nothing)"))) + " at frame " + frame +
      ".\nOver the episode: first branch " + yes + " frames, else " + no + ".";
  }
  tipEl.textContent = text;
  tipEl.hidden = false;
  tipEl.style.left = Math.min(window.innerWidth - 370, hover.x + 14) + "px";
  tipEl.style.top = (hover.y + 16) + "px";
}
prog.addEventListener("mousemove", (ev) => {
  const el = ev.target.closest(".sensor, .kw, .cond");
  hover = el ? { el: el, x: ev.clientX, y: ev.clientY } : null;
  tip();
});
prog.addEventListener("mouseleave", () => { hover = null; tip(); draw(); });

for (const b of document.querySelectorAll("button")) b.addEventListener("click", () => b.blur());
$("play").addEventListener("click", () => setPlaying(!playing));
$("back").addEventListener("click", () => { setPlaying(false); seek(frame - 1); });
$("fwd").addEventListener("click", () => { setPlaying(false); seek(frame + 1); });
$("scrub").addEventListener("input", (ev) => seek(Number(ev.target.value)));
$("speed").addEventListener("change", (ev) => { speed = Number(ev.target.value); });
$("agent").addEventListener("change", (ev) => {
  agent = E.agents.find((a) => String(a.id) === ev.target.value) || null; legend(); seek(frame);
});
$("seed").addEventListener("change", (ev) => { setPlaying(false); load(Number(ev.target.value)); });
const seekAt = (ev) => {
  const r = tl.getBoundingClientRect();
  seek((ev.clientX - r.left - 1) / (r.width - 2) * E.N);
};
let dragging = false;
tl.addEventListener("mousedown", (ev) => { dragging = true; setPlaying(false); seekAt(ev); });
window.addEventListener("mousemove", (ev) => { if (dragging) seekAt(ev); });
window.addEventListener("mouseup", () => { dragging = false; });
arena.addEventListener("click", (ev) => {
  const r = arena.getBoundingClientRect(), mx = ev.clientX - r.left, my = ev.clientY - r.top;
  let best = null, bd = 1e9;
  for (const a of E.agents) {
    const t = trackOf(a.id, frame);
    if (!t) continue;
    const n = sample(t, frame), [cx, cy] = px(t.x[n] / D.quant, t.y[n] / D.quant), d = Math.hypot(cx - mx, cy - my);
    if (d < bd) { bd = d; best = a; }
  }
  if (best && bd < 30) { agent = best; $("agent").value = String(best.id); legend(); seek(frame); }
});
document.addEventListener("keydown", (ev) => {
  if (ev.target.tagName === "SELECT" || ev.target.tagName === "INPUT" && ev.key !== " ") return;
  const step = ev.shiftKey ? D.fps : 1;
  if (ev.key === " ") { setPlaying(!playing); }
  else if (ev.key === "ArrowRight") { setPlaying(false); seek(frame + step); }
  else if (ev.key === "ArrowLeft") { setPlaying(false); seek(frame - step); }
  else if (ev.key === "Home") { seek(0); }
  else if (ev.key === "End") { seek(E.N); }
  else return;
  ev.preventDefault();
});

$("game").textContent = D.game + " replay";
$("note").textContent = D.note;
const seedSel = $("seed");
D.episodes.forEach((ep, k) => {
  const o = document.createElement("option");
  o.value = k; o.textContent = ep.seed + " (score " + fmt(ep.score) + ")";
  seedSel.appendChild(o);
});
$("seedbox").style.display = D.episodes.length > 1 ? "" : "none";
window.replay = { seek: seek, play: () => setPlaying(true), pause: () => setPlaying(false),
  get frame() { return frame; }, get frames() { return E.N; }, decision: () => decision(frame),
  load: load };
load(0);
})();
