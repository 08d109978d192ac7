// The world canvas: the world's scene (hitab.model.scene) painted shape by shape, one painter per shape,
// copies of the world side by side, agents coloured by state; a click picks an agent.
import { $, el } from "./dom.js";
import { BUMPED, CARRYING, OS, OV, OX, OY, PALETTE, RF, RH, RL, RS, RX, RY } from "./facts.js";
import { app } from "./page.js";
import { quiet, send } from "./conn.js";
import { describeMember, focusOf, groupColour, paintCoordinators, paintLinks, placeCoordinators, teamOf } from "./team.js";

const canvas = $("#world");
const ctx = canvas.getContext("2d");
const STATE_COLOURS = ["#3b5bdb", "#0c8599", "#e8590c", "#2f9e44", "#ae3ec9", "#f08c00", "#c2255c", "#1098ad",
  "#5c940d", "#6741d9", "#d9480f", "#495057"];
// Colours go to states in the order they first appear, so the few on screen never share one.
const colourOf = new Map();
function stateColour(label) {
  const leaf = label.split("/").pop();
  if (!colourOf.has(leaf)) colourOf.set(leaf, STATE_COLOURS[colourOf.size % STATE_COLOURS.length]);
  return colourOf.get(leaf);
}
/** With at most this many agents, the chosen agent's field of view has an edge. */
const FEW = 24;
const TAU = 2 * Math.PI;

/** A scene's colour: "#rrggbb", or a name of the palette the server sent. */
function colour(c) {
  if (c == null) return null;
  return c[0] === "#" ? c : PALETTE[c] || PALETTE.other;
}
function rgba(hex, a) {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${n >> 16},${(n >> 8) & 255},${n & 255},${a})`;
}
/** A shape's field holds one value for all its items or one per item. */
const each = (v, i) => (Array.isArray(v) ? v[i] : v);
/** The panels a shape is in: the one it names, or every one. */
function panels(copy) {
  if (copy != null) return [copy];
  return Array.from({ length: app.scene.copies }, (_, c) => c);
}
const panelOf = (a) => (app.scene.per_copy ? Math.floor(a / app.scene.per_copy) : 0);

let pictured = false;
export function setScene(scene) {
  app.scene = scene;
  // A line the world shows above its drawing for the episode (an instruction world's mission).
  const caption = $("#caption");
  caption.textContent = scene.caption || "";
  caption.hidden = !scene.caption;
  pictured = scene.layers.some((l) => l.shape === "picture");
  showPicture(pictured);
  layout();
  app.dirty = true;
}

// A world that draws itself (a Picture, such as an environment's rgb_array frames) replaces the canvas:
// its picture is fetched as PNG, one at a time.
const PICTURE_URL = "/api/env-frame";
let envImg = null, envLoading = false, envShownTick = -1;
function showPicture(on) {
  if (on && !envImg) {
    envImg = el("img", { id: "env-frame", alt: "the environment, as it draws itself" });
    envImg.addEventListener("load", () => { envLoading = false; });
    envImg.addEventListener("error", () => { envLoading = false; });
    $("#canvas-wrap").append(envImg);
  }
  if (envImg) envImg.hidden = !on;
  canvas.hidden = on;
  envShownTick = -1;
}

function drawPicture() {
  const tick = app.header ? app.header.tick : 0;
  if (envLoading || tick === envShownTick) return;
  envLoading = true;
  envShownTick = tick;
  const token = new URLSearchParams(location.search).get("token");
  envImg.src = `${PICTURE_URL}?tick=${tick}` + (token ? `&token=${encodeURIComponent(token)}` : "");
  envImg.dataset.tick = String(tick);
}

/** Where each copy of the world goes on the canvas (copies side by side in a grid). */
function layout() {
  const s = app.scene;
  if (!s || pictured) return;
  const wrap = $("#canvas-wrap");
  const cssW = Math.max(200, wrap.clientWidth);
  const cols = Math.ceil(Math.sqrt(s.copies)), rows = Math.ceil(s.copies / cols);
  const W = s.width, H = s.height;
  const pad = 10, gap = cols > 1 ? 6 : 0;
  const cell = (cssW - 2 * pad - gap * (cols - 1)) / cols;
  const scale = cell / W;
  // Leave room under the canvas for the controls and the status line.
  const cssH = Math.min(2 * pad + rows * H * scale + gap * (rows - 1), Math.max(260, window.innerHeight - 300));
  const dpr = window.devicePixelRatio || 1;
  canvas.style.height = `${cssH}px`;
  canvas.width = Math.round(cssW * dpr);
  canvas.height = Math.round(cssH * dpr);
  const fit = Math.min(scale, (cssH - 2 * pad - gap * (rows - 1)) / (rows * H));
  const used = cols * W * fit + gap * (cols - 1);
  const left = Math.max(pad, (cssW - used) / 2);
  app.view = { cols, rows, W, H, scale: fit, pad, left, gap, dpr, cssW, cssH };
  drawLegend();
}

function toScreen(copy, x, y) {
  const v = app.view;
  const c = copy % v.cols, r = Math.floor(copy / v.cols);
  const ox = v.left + c * (v.W * v.scale + v.gap), oy = v.pad + r * (v.H * v.scale + v.gap);
  return [ox + x * v.scale, oy + (v.H - y) * v.scale];
}

export function draw() {
  requestAnimationFrame(draw);
  const now = performance.now();
  if (now - app.fpsT0 >= 1000) {
    app.fpsShown = (app.framesSeen * 1000) / (now - app.fpsT0);
    app.framesSeen = 0;
    app.fpsT0 = now;
    $("#hud-fps").textContent = `${app.fpsShown.toFixed(0)} fps`;
    const ms = app.painted > app.paintedBefore ? (app.paintMs - app.paintMsBefore) / (app.painted - app.paintedBefore) : 0;
    app.paintedBefore = app.painted; app.paintMsBefore = app.paintMs;
    $("#hud-fps").title = `frames painted per second (${ms.toFixed(1)} ms to paint one)`;
  }
  if (app.scene && pictured) {
    if (app.dirty && app.header) { app.dirty = false; app.framesSeen++; app.painted++; drawPicture(); drawLegend(); }
    if (envLoading || envShownTick !== (app.header ? app.header.tick : 0)) app.dirty = true;
    return;
  }
  if (!app.dirty || !app.scene || !app.view || !app.robots) return;
  const t0 = performance.now();
  app.dirty = false;
  app.framesSeen++;
  app.painted++;
  const v = app.view, s = app.scene;
  ctx.setTransform(v.dpr, 0, 0, v.dpr, 0, 0);
  ctx.clearRect(0, 0, v.cssW, v.cssH);
  for (const layer of s.layers) {
    const paint = PAINTERS[layer.shape];
    if (paint) paint(layer, s);
    else if (!warned.has(layer.shape)) { warned.add(layer.shape); console.warn(`no painter for the shape ${layer.shape}`); }
  }
  drawLegend();
  app.paintMs += performance.now() - t0;  // what painting costs (the HUD's tooltip says it per frame)
}
const warned = new Set();

// ------------------------------------------------------------------ one painter per shape

/** A rectangle: a floor with its walls. */
function paintRect(L, s) {
  const v = app.view;
  for (const c of panels(L.copy)) {
    const [x0, y0] = toScreen(c, L.x0, L.y1);
    const w = (L.x1 - L.x0) * v.scale, hh = (L.y1 - L.y0) * v.scale;
    if (L.fill) { ctx.fillStyle = colour(L.fill); ctx.fillRect(x0, y0, w, hh); }
    if (L.stroke) { ctx.strokeStyle = colour(L.stroke); ctx.lineWidth = L.line; ctx.strokeRect(x0, y0, w, hh); }
  }
  void s;
}

/** Straight lines. */
function paintSegments(L, s) {
  for (const c of panels(L.copy)) {
    ctx.strokeStyle = colour(L.stroke); ctx.lineWidth = L.line;
    ctx.beginPath();
    for (const [x0, y0, x1, y1] of L.lines) {
      const [a, b] = toScreen(c, x0, y0), [d, e] = toScreen(c, x1, y1);
      ctx.moveTo(a, b); ctx.lineTo(d, e);
    }
    ctx.stroke();
  }
  void s;
}

/** Things at points, fixed or moving (rows of the frame's objects): halo, body, share held, name. */
function paintMarks(L, s) {
  const v = app.view, O = app.objects, m = O ? O.length / OS : 0;
  for (let i = 0; i < L.count; i++) {
    let x, y, val = 1;
    if (L.moving != null) {
      const row = L.moving + i;
      if (row >= m) continue;
      x = O[row * OS + OX]; y = O[row * OS + OY]; val = O[row * OS + OV];
    } else {
      x = L.x[i]; y = L.y[i];
    }
    if (L.value === "present" && !(val > 0)) continue;
    const fill = colour(each(L.fill, i)), stroke = colour(each(L.stroke, i)), halo = each(L.halo, i);
    const r = Math.max(each(L.r, i) * v.scale, L.px), rh = r * L.aspect;
    for (const c of panels(each(L.copy, i))) {
      const [px, py] = toScreen(c, x, y);
      if (halo > 0) {
        const hc = fill || stroke || PALETTE.other;
        ctx.fillStyle = hc + "22"; ctx.strokeStyle = hc + "99"; ctx.lineWidth = 1;
        ctx.beginPath(); ctx.arc(px, py, halo * v.scale, 0, TAU); ctx.fill(); ctx.stroke();
      }
      if (each(L.mark, i) === "square") {
        if (fill) { ctx.fillStyle = fill; ctx.fillRect(px - r, py - rh, 2 * r, 2 * rh); }
        if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = L.line; ctx.strokeRect(px - r, py - rh, 2 * r, 2 * rh); }
      } else {
        ctx.beginPath(); ctx.arc(px, py, r, 0, TAU);
        if (fill) { ctx.fillStyle = fill; ctx.fill(); }
        if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = L.line; ctx.stroke(); }
      }
      if (L.value === "share" && val > 0) {
        ctx.fillStyle = colour(L.share); ctx.beginPath(); ctx.moveTo(px, py);
        ctx.arc(px, py, r, -Math.PI / 2, -Math.PI / 2 + TAU * Math.min(val, 1)); ctx.closePath(); ctx.fill();
      }
      if (L.labels) {
        ctx.fillStyle = "#6b7280"; ctx.font = "11px system-ui, sans-serif";
        ctx.fillText(L.labels[i], px + r + 3, py + rh + 10);
      }
    }
  }
}

/** Each agent's field of view, under what it sees, clipped to its panel's walls. */
function paintViews(L, s) {
  const v = app.view, h = app.header, R = app.robots;
  const base = colour(L.colour);
  for (let a = 0; a < h.n; a++) {
    const c = panelOf(a);
    const x = R[a * RS + RX], y = R[a * RS + RY], hd = R[a * RS + RH];
    const fov = each(L.fov, a), rng = each(L.range, a);
    const [px, py] = toScreen(c, x, y);
    const [x0, y0] = toScreen(c, 0, s.height);
    ctx.save();
    ctx.beginPath(); ctx.rect(x0, y0, s.width * v.scale, s.height * v.scale); ctx.clip();
    const mine = a === h.agent && h.level === 0;
    ctx.fillStyle = rgba(base, mine ? 0.09 : 0.05);
    ctx.beginPath(); ctx.moveTo(px, py);
    ctx.arc(px, py, rng * v.scale, -hd - fov / 2, -hd + fov / 2);
    ctx.closePath(); ctx.fill();
    if (mine && h.n <= FEW) { ctx.strokeStyle = rgba(base, 0.35); ctx.lineWidth = 1; ctx.stroke(); }
    ctx.restore();
  }
}

/** Where agent a is drawn: its panel, its pose, lifted above its point if the shape says so. */
function agentAt(L, a) {
  const R = app.robots;
  const [px, py] = toScreen(panelOf(a), R[a * RS + RX], R[a * RS + RY]);
  return [px, py - (L.lift && L.lift.length ? L.lift[a] : 0)];
}

/** Where every agent is drawn this frame (as agentAt says), worked out once: two arrays, no garbage. */
let SX = new Float32Array(0), SY = new Float32Array(0);
function placeAgents(L) {
  const n = app.header.n, R = app.robots, v = app.view, per = app.scene.per_copy;
  if (SX.length < n) { SX = new Float32Array(n); SY = new Float32Array(n); }
  const lift = L.lift && L.lift.length ? L.lift : null, cw = v.W * v.scale + v.gap, ch = v.H * v.scale + v.gap;
  for (let a = 0; a < n; a++) {
    const copy = per ? Math.floor(a / per) : 0;
    const ox = v.left + (copy % v.cols) * cw, oy = v.pad + Math.floor(copy / v.cols) * ch;
    SX[a] = ox + R[a * RS + RX] * v.scale;
    SY[a] = oy + (v.H - R[a * RS + RY]) * v.scale - (lift ? lift[a] : 0);
  }
}

function agentRadius(L, a) {
  const r = each(L.r, a) * app.view.scale;
  return Math.max(L.px, L.max_px != null ? Math.min(L.max_px, r) : r);
}

/** The agents, coloured by state: plain marks in one path per state (thousands of them), or each with
 * its edge, heading, flags and label. */
function paintAgents(L, s) {
  const h = app.header, R = app.robots;
  const chosen = h.level === 0 && h.agent < h.n ? h.agent : -1;
  // In a team, each agent's link to its coordinator under the agents, the coordinators over them.
  placeAgents(L);
  const team = teamOf(h);
  if (team) { placeCoordinators(team, SX, SY); paintLinks(ctx, team, SX, SY); }
  paintMembers(L, s, h, R, chosen, team);
  if (team) paintCoordinators(ctx, team, (h.levels || [])[0], focusOf(team, h), SX, SY);
}

function paintMembers(L, s, h, R, chosen, team) {
  if (!L.outline && !L.heading && h.n > L.labels) {
    const byLabel = new Map();
    for (let a = 0; a < h.n; a++) {
      const li = R[a * RS + RL];
      if (!byLabel.has(li)) byLabel.set(li, []);
      byLabel.get(li).push(a);
    }
    const mark = (who) => {
      ctx.beginPath();
      for (const a of who) {
        const px = SX[a], py = SY[a], r = agentRadius(L, a);
        if (L.mark === "square") ctx.rect(px - r, py - r, 2 * r, 2 * r);
        else { ctx.moveTo(px + r, py); ctx.arc(px, py, r, 0, TAU); }
      }
    };
    for (const [li, who] of byLabel) {
      ctx.fillStyle = stateColour(h.labels[li] || "");
      mark(who);
      ctx.fill();
    }
    if (team && agentRadius(L, 0) >= EDGED) {
      // Big enough to show both: the edge in the coordinator's colour, one path per colour; roles by letter.
      ctx.lineWidth = 1.5;
      team.byColour.forEach((who, c) => { if (who.length) { ctx.strokeStyle = groupColour(c); mark(who); ctx.stroke(); } });
      paintRoles(L, h, team);
    }
    if (chosen >= 0) {
      const [px, py] = agentAt(L, chosen);
      ctx.strokeStyle = "#111"; ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(px, py, 2 * agentRadius(L, chosen) + 5, 0, TAU); ctx.stroke();
    }
    return;
  }
  for (let a = 0; a < h.n; a++) {
    const c = panelOf(a);
    const hd = R[a * RS + RH], lab = h.labels[R[a * RS + RL]] || "", fl = R[a * RS + RF];
    const px = SX[a], py = SY[a];
    const r = agentRadius(L, a);
    const mine = a === chosen;
    ctx.fillStyle = stateColour(lab);
    ctx.beginPath();
    if (L.mark === "square") ctx.rect(px - r, py - r, 2 * r, 2 * r);
    else ctx.arc(px, py, r, 0, TAU);
    ctx.fill();
    if (team && team.groups[a] >= 0) {
      // In a team the edge is the colour of the agent's coordinator, and a letter inside names its role.
      ctx.lineWidth = mine ? 3.5 : 2.5;
      ctx.strokeStyle = fl & CARRYING ? colour("carrying") : groupColour(team.groups[a]);
      ctx.stroke();
    } else if (L.outline) {
      ctx.lineWidth = mine ? 3 : 1.5;
      ctx.strokeStyle = fl & CARRYING ? colour("carrying") : mine ? "#111" : "#222";
      ctx.stroke();
      if (mine) {
        ctx.strokeStyle = "rgba(17,17,17,0.35)"; ctx.lineWidth = 1; ctx.setLineDash([3, 3]);
        ctx.beginPath(); ctx.arc(px, py, r + 6, 0, TAU); ctx.stroke(); ctx.setLineDash([]);
      }
    }
    if (L.heading) {
      ctx.strokeStyle = "#fff"; ctx.lineWidth = Math.max(1.5, r / 4);
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px + Math.cos(hd) * r * 1.5, py - Math.sin(hd) * r * 1.5); ctx.stroke();
    }
    if (fl & BUMPED) {
      ctx.strokeStyle = colour("bumped"); ctx.lineWidth = 2;
      ctx.beginPath(); ctx.arc(px, py, r + 3, 0, TAU); ctx.stroke();
    }
    if (h.n <= L.labels) {
      ctx.font = mine ? "600 13px system-ui, sans-serif" : "12px system-ui, sans-serif";
      const tw = ctx.measureText(lab).width;
      // Above and to the right, clear of what the agent is touching (to the left near the right wall).
      const [wallX] = toScreen(c, s.width, 0);
      const lx = px + r * 0.7 + 4 + tw + 8 > wallX ? px - r * 0.7 - 10 - tw : px + r * 0.7 + 4, ly = py - r - 10;
      ctx.fillStyle = "rgba(255,255,255,0.85)";
      ctx.fillRect(lx, ly - 9, tw + 6, 17);
      ctx.fillStyle = "#1f2328";
      ctx.fillText(lab, lx + 3, ly + 4);
    }
  }
  if (team) paintRoles(L, h, team);
}

/** Agents drawn at least this many pixels across (radius) show their coordinator's colour as an edge. */
const EDGED = 3;
/** ... and at least this many, their role's letter. */
const LETTERED = 4;

/** Each agent's role, a letter inside it, where it is big enough to read: one font, one colour. */
function paintRoles(L, h, team) {
  if (!team.hasRoles) return;
  ctx.fillStyle = "#fff"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
  let size = -1;
  for (let a = 0; a < h.n; a++) {
    const role = team.roles[a], r = agentRadius(L, a);
    if (!role || r < LETTERED) continue;
    const px = Math.max(9, Math.round(r));
    if (px !== size) { size = px; ctx.font = `600 ${px}px system-ui, sans-serif`; }
    ctx.fillText(role[0].toUpperCase(), SX[a], SY[a]);
  }
  ctx.textAlign = "start"; ctx.textBaseline = "alphabetic";
}

/** What the hover card says of agent a: its state, its role, its coordinator and what that does. */
function describeAgent(a) {
  const h = app.header, R = app.robots, team = teamOf(h);
  const lines = [`agent ${a}: ${h.labels[R[a * RS + RL]] || "?"}`];
  return team ? lines.concat(describeMember(team, a, (h.levels || [])[0])) : lines;
}

/** A world that draws itself: its picture stands in for the canvas (see drawPicture). */
function paintPicture() {}

const PAINTERS = {
  rect: paintRect, segments: paintSegments, marks: paintMarks, views: paintViews, agents: paintAgents,
  picture: paintPicture,
};

function drawLegend() {
  const h = app.header;
  if (!h) return;
  // One entry per colour: agents are coloured by their innermost state, so "approach/start" and "servo/start"
  // share one, named by that state (the full paths in its tooltip, as they were when the entries changed).
  const byLeaf = new Map();
  for (const l of h.labels) {
    const leaf = l.split("/").pop();
    if (!byLeaf.has(leaf)) byLeaf.set(leaf, []);
    byLeaf.get(leaf).push(l);
  }
  const leaves = [...byLeaf.keys()].sort();
  const key = leaves.join("|");
  const box = $("#legend");
  if (box.dataset.key === key) return;  // a swarm's paths change many times a second, its states' colours seldom
  box.dataset.key = key;
  box.replaceChildren(...leaves.map((leaf) =>
    el("span", { title: byLeaf.get(leaf).join(", ") }, el("i", { style: `background:${stateColour(leaf)}` }), leaf)));
}

/** The agent under the pointer (within 24 px), or -1, and where the pointer is on the canvas. */
function agentUnder(ev) {
  const s = app.scene, h = app.header, R = app.robots;
  const L = s && !pictured ? s.layers.find((l) => l.shape === "agents") : null;
  if (!L || !h || !R || !app.view) return [-1, 0, 0];
  const rect = canvas.getBoundingClientRect();
  const mx = ev.clientX - rect.left, my = ev.clientY - rect.top;
  let best = -1, bestD = 1e9;
  for (let a = 0; a < h.n; a++) {
    const [px, py] = agentAt(L, a);
    const d = Math.hypot(px - mx, py - my);
    if (d < bestD) { bestD = d; best = a; }
  }
  return [bestD < 24 ? best : -1, mx, my];
}

canvas.addEventListener("click", (ev) => {
  const [a] = agentUnder(ev);
  if (a >= 0) quiet(send("select", { level: 0, index: a }));
});

// In a team, a card under the pointer says who an agent is: its state, role and coordinator.
const card = el("div", { id: "hover-card", class: "hover-card", role: "tooltip", hidden: true });
$("#canvas-wrap").append(card);
canvas.addEventListener("mousemove", (ev) => {
  const h = app.header;
  const [a, mx, my] = teamOf(h) ? agentUnder(ev) : [-1, 0, 0];
  card.hidden = a < 0;
  if (a !== app.pointed) { app.pointed = a; app.dirty = true; }  // its coordinator is drawn in focus
  if (a < 0) return;
  card.replaceChildren(...describeAgent(a).map((t) => el("div", { text: t })));
  card.dataset.agent = String(a);
  card.style.left = `${mx + 14}px`;
  card.style.top = `${my + 10}px`;
});
canvas.addEventListener("mouseleave", () => { card.hidden = true; app.pointed = -1; app.dirty = true; });
window.addEventListener("resize", () => { layout(); app.dirty = true; });
