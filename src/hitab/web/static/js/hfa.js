// The HFA being trained: its state buttons, its diagram with the current state lit, and a state's rules.
import { $, clip, el, svg } from "./dom.js";
import { FLAGS } from "./facts.js";
import { app, STATE_KEYS, status } from "./page.js";
import { api, quiet, send } from "./conn.js";
import { fillExampleFilter } from "./examples.js";
import { correctOrPropose } from "./propose.js";

/** Light the state a frame's header says the trained HFA is in (none when another HFA runs on top). */
export function highlight(h) {
  const top = h.stack && h.stack.length ? h.stack[0][1] : null;
  const inHfa = h.stack && h.stack.length && h.stack[0][0] === h.hfa;
  setCurrent(inHfa ? top : null, h.stack || []);
}

function setCurrent(state, stack) {
  if (state === app.currentState && stack.length === (app.stackLen || 0)) return;
  app.currentState = state;
  app.stackLen = stack.length;
  for (const b of document.querySelectorAll("#state-buttons .state-btn")) {
    b.classList.toggle("current", b.dataset.state === state);
  }
  for (const g of document.querySelectorAll("#diagram .node")) {
    g.classList.toggle("current", g.dataset.state === state);
  }
  $("#stack-line").textContent = stack.length ? stack.map(([h, s]) => `${h}:${s}`).join("  ›  ") : "";
}

function stateButtons(doc) {
  const box = $("#state-buttons");
  app.stateKeys.clear();
  if (!doc) { box.replaceChildren(); return; }
  let i = 0;
  const btns = [];
  for (const st of doc.states) {
    if (st.name === "start") continue;
    const key = i < STATE_KEYS.length ? STATE_KEYS[i] : null;
    i++;
    if (key) app.stateKeys.set(key, st.name);
    btns.push(el("button", {
      class: "state-btn" + (st.kind === "flag" ? " flag" : "") + (st.name === app.currentState ? " current" : ""),
      dataset: { state: st.name }, title: `${st.signature}${key ? ` (key ${key})` : ""}`,
      onclick: () => chooseState(st.name),
    }, el("span", { class: "nm", text: st.name }), el("span", { class: "bh", text: st.signature }),
    key ? el("kbd", { text: key }) : null));
  }
  box.replaceChildren(...btns);
}

export function chooseState(name) {
  const b = document.querySelector(`#state-buttons .state-btn[data-state="${CSS.escape(name)}"]`);
  if (b) { b.classList.remove("pulse"); void b.offsetWidth; b.classList.add("pulse"); }
  if (app.mode === "testing") correctOrPropose(name);
  else quiet(send("choose", { state: name }));
}

export async function refreshHFA(force = false) {
  if (!app.hfa) { app.hfaDoc = null; stateButtons(null); drawDiagram(null); fillExampleFilter(null); return; }
  if (!force && app.hfaDoc && app.hfaDoc.name === app.hfa) return;
  const name = app.hfa;
  try {
    const doc = await api(`/api/hfa/${encodeURIComponent(name)}`);
    if (name !== app.hfa) return;
    const changed = !app.hfaDoc || app.hfaDoc.name !== doc.name ||
      JSON.stringify(app.hfaDoc.states) !== JSON.stringify(doc.states);
    app.hfaDoc = doc;
    if (changed) { stateButtons(doc); fillExampleFilter(doc); }
    drawDiagram(doc);
    app.currentState = undefined; // re-apply the highlight to the new elements
    if (app.header) highlight(app.header);
  } catch (e) {
    status(`could not read ${name}: ${e.message}`, "error");
  }
}

/** Columns by distance from start along the edges; flags at the right. */
function placeStates(doc) {
  const names = doc.states.map((s) => s.name);
  const kind = Object.fromEntries(doc.states.map((s) => [s.name, s.kind]));
  const out = new Map(names.map((n) => [n, []]));
  for (const e of doc.edges) if (out.has(e.from) && e.from !== e.to) out.get(e.from).push(e.to);
  const depth = new Map([["start", 0]]);
  const queue = ["start"];
  while (queue.length) {
    const n = queue.shift();
    for (const m of out.get(n) || []) if (!depth.has(m) && !FLAGS.has(m) && kind[m] !== "flag") { depth.set(m, depth.get(n) + 1); queue.push(m); }
  }
  const plain = names.filter((n) => n !== "start" && kind[n] !== "flag");
  // At most two columns between start and the flags, so the diagram stays readable in its panel.
  for (const n of plain) depth.set(n, Math.min(depth.get(n) || 1, 2));
  const maxD = Math.max(1, ...plain.map((n) => depth.get(n)));
  for (const n of names) if (kind[n] === "flag" && n !== "start") depth.set(n, maxD + 1);
  const cols = new Map();
  for (const n of names) {
    const d = depth.get(n);
    if (!cols.has(d)) cols.set(d, []);
    cols.get(d).push(n);
  }
  return { depth, cols, ncols: Math.max(...cols.keys()) + 1 };
}

function drawDiagram(doc) {
  const box = $("#diagram");
  if (!doc) { box.replaceChildren(el("p", { class: "dim", text: "The HFA being trained is drawn here." })); return; }
  const { cols, ncols } = placeStates(doc);
  const NW = 112, NH = 44, GX = 44, GY = 22;
  const maxRows = Math.max(...[...cols.values()].map((c) => c.length));
  const W = ncols * NW + (ncols - 1) * GX + 20, H = maxRows * NH + (maxRows - 1) * GY + 24;
  const pos = new Map();
  for (const [d, list] of cols) {
    const colH = list.length * NH + (list.length - 1) * GY;
    list.forEach((n, i) => pos.set(n, { x: 10 + d * (NW + GX) + NW / 2, y: (H - colH) / 2 + i * (NH + GY) + NH / 2 }));
  }
  const root = svg("svg", { viewBox: `0 0 ${W} ${H}`, role: "img", "aria-label": `diagram of ${doc.name}` });
  root.append(svg("defs", {},
    svg("marker", { id: "arrow", viewBox: "0 0 10 10", refX: "9", refY: "5", markerWidth: "7", markerHeight: "7", orient: "auto-start-reverse" },
      svg("path", { d: "M0,0 L10,5 L0,10 z", fill: "#8a8f98" }))));
  const pairs = new Set(doc.edges.map((e) => `${e.from}>${e.to}`));
  const kindOf = Object.fromEntries(doc.states.map((s) => [s.name, s.kind]));
  const edgeLayer = svg("g", {});
  for (const e of doc.edges) {
    const a = pos.get(e.from), b = pos.get(e.to);
    if (!a || !b || e.from === e.to) continue;
    const both = pairs.has(`${e.to}>${e.from}`);
    const dx = b.x - a.x, dy = b.y - a.y, len = Math.hypot(dx, dy) || 1;
    const nx = -dy / len, ny = dx / len;
    // Edges that would run through a node in between (same row or same column) arc around it.
    const skips = (Math.abs(dy) < 1 && Math.abs(dx) > NW + GX + 5) || (Math.abs(dx) < 1 && Math.abs(dy) > NH + GY + 5);
    const bend = (both ? 18 : 0) + (skips ? 70 : 0);
    const mx = (a.x + b.x) / 2 + nx * bend, my = (a.y + b.y) / 2 + ny * bend;
    const p0 = edgePoint(a, mx, my, kindOf[e.from], NW, NH), p1 = edgePoint(b, mx, my, kindOf[e.to], NW, NH);
    edgeLayer.append(svg("path", {
      class: "edge" + (e.learned ? "" : " demo"), d: `M${p0.x},${p0.y} Q${mx},${my} ${p1.x},${p1.y}`, "marker-end": "url(#arrow)",
    }));
    if (e.examples) {
      edgeLayer.append(svg("text", { class: "edge-label", x: mx + nx * 6, y: my + ny * 6 - 2, "text-anchor": "middle" },
        `${e.examples}×`));
    }
  }
  root.append(edgeLayer);
  for (const st of doc.states) {
    const p = pos.get(st.name);
    const g = svg("g", {
      class: `node ${st.kind}${st.name === "start" ? " start" : ""}${st.name === app.picked ? " picked" : ""}`,
      "data-state": st.name, tabindex: "0",
    });
    g.dataset.state = st.name;
    if (st.kind === "flag") {
      g.append(svg("circle", { cx: p.x, cy: p.y, r: NH / 2 }));
      g.append(svg("text", { x: p.x, y: p.y }, st.name));
    } else {
      g.append(svg("rect", { x: p.x - NW / 2, y: p.y - NH / 2, width: NW, height: NH, rx: 9 }));
      g.append(svg("text", { x: p.x, y: p.y - 7 }, st.name));
      g.append(svg("text", { class: "bh", x: p.x, y: p.y + 10 }, clip(st.signature, 19)));
      if (st.learned) g.append(svg("circle", { class: "learned-dot", cx: p.x + NW / 2 - 8, cy: p.y - NH / 2 + 8, r: 3.5 }));
    }
    const title = svg("title", {}, `${st.name}: ${st.signature}${st.learned ? " (learned)" : ""} — click for its rules`);
    g.append(title);
    g.addEventListener("click", () => { app.picked = st.name; showRules(); markPicked(); });
    root.append(g);
  }
  root.style.maxWidth = `${Math.round(W * 1.15)}px`; // small HFAs are not blown up
  box.replaceChildren(root, el("p", { class: "legend-text",
    text: "solid: learned transition · dashed: demonstrated, not yet learned · n×: examples · green dot: the state has learned rules · click a state for its rules" }));
}

function edgePoint(c, tx, ty, kind, NW, NH) {
  const dx = tx - c.x, dy = ty - c.y, len = Math.hypot(dx, dy) || 1;
  if (kind === "flag") return { x: c.x + (dx / len) * (NH / 2 + 2), y: c.y + (dy / len) * (NH / 2 + 2) };
  const sx = Math.abs(dx) > 1e-6 ? (NW / 2 + 2) / Math.abs(dx) : Infinity;
  const sy = Math.abs(dy) > 1e-6 ? (NH / 2 + 2) / Math.abs(dy) : Infinity;
  const s = Math.min(sx, sy);
  return { x: c.x + dx * s, y: c.y + dy * s };
}

function markPicked() {
  for (const g of document.querySelectorAll("#diagram .node")) g.classList.toggle("picked", g.dataset.state === app.picked);
}

export async function showRules() {
  if (!app.hfa || !app.picked) return;
  $("#rules-state").textContent = `${app.picked} →`;
  try {
    const r = await api(`/api/rules?hfa=${encodeURIComponent(app.hfa)}&state=${encodeURIComponent(app.picked)}`);
    $("#rules-state").textContent = r.summary;
    $("#rules").textContent = r.rules;
  } catch (e) {
    $("#rules").textContent = e.message;
  }
}
