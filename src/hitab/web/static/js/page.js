// What every part of the page shares: the page's state, the status line and its log, debouncing.
import { $, el } from "./dom.js";

export const STATE_KEYS = ["1", "2", "3", "4", "5", "6", "7", "8", "9", "0"];

export const app = {
  ws: null, connected: false, youDrive: false, driver: false, nextId: 1, pending: new Map(),
  scene: null, info: null, header: null, robots: null, objects: null, dirty: false,
  hfa: undefined, hfaDoc: null, library: null, picked: null, tab: "diagram",
  framesSeen: 0, painted: 0, paintMs: 0, paintedBefore: 0, paintMsBefore: 0, received: 0, fpsShown: 0, fpsT0: performance.now(), lastTick: -1, retry: 500,
  stateKeys: new Map(), currentState: null, mode: "training", lastLevel: 0, team: null, pointed: -1,
};
window.hitabPage = app; // for a curious developer's console; the page itself never reads it back

const timers = {};
export function soon(key, fn, ms) {
  clearTimeout(timers[key]);
  timers[key] = setTimeout(fn, ms);
}

// Flags raised as the agents run come many a second: they go to the log, and to the status line only once
// what was last said there for the person ("saved approach_ball", an error) has had time to be read.
const MINOR = new Set(["flag"]);
const READ_MS = 4000;
let lastEvent = { event: "", text: "", t: 0 };
export function status(text, kind = "", event = "") {
  const s = $("#status");
  const now = performance.now();
  if (MINOR.has(event) && !MINOR.has(lastEvent.event) && now - lastEvent.t < READ_MS) { log(text, kind); return; }
  // Switching to testing says two things at once: what was learned, and the new mode.
  const shown = event === "mode" && lastEvent.event === "learned" && now - lastEvent.t < 500 ? `${lastEvent.text}; ${text}` : text;
  s.textContent = shown;
  s.classList.toggle("error", kind === "error");
  lastEvent = { event, text, t: now };
  log(text, kind);
}

export function log(text, kind = "") {
  const ol = $("#log");
  const t = new Date();
  const hh = t.toTimeString().slice(0, 8);
  app.logged = (app.logged || 0) + 1;
  const top = ol.firstElementChild;
  if (top && top.dataset.text === text) {
    // The same thing again (a flag raised every tick at the ball): one line, counted.
    const times = Number(top.dataset.times) + 1;
    top.dataset.times = String(times);
    top.dataset.n = String(app.logged);
    top.querySelector("time").textContent = hh;
    top.querySelector(".times").textContent = `×${times}`;
    return;
  }
  ol.prepend(el("li", { class: kind, dataset: { n: app.logged, text, times: 1 } },
    el("time", { text: hh }), el("span", { text }), el("span", { class: "times" })));
  while (ol.children.length > 60) ol.lastChild.remove();
}
