// hitab trainer page: one WebSocket for frames and commands, plain HTTP reads for the rest.
// No framework, no build step and nothing fetched from elsewhere: the package serves every byte of
// the page, as native ES modules under /static/js/. This module routes what the server sends.
import { $ } from "./js/dom.js";
import { MAGIC, OS, RS, setFacts } from "./js/facts.js";
import { app, log, soon, status } from "./js/page.js";
import { connect, quiet, send, setConn } from "./js/conn.js";
import { setScene, draw } from "./js/world.js";
import { fillLevels, hideEpisodeEnd, onHeader, setControl, setMode, showEpisodeEnd } from "./js/header.js";
import { refreshHFA, showRules } from "./js/hfa.js";
import { refreshExamples } from "./js/examples.js";
import { refreshLibrary, whenLibrary } from "./js/library.js";
import { drawLibrary } from "./js/libview.js";
import { fillNewForm } from "./js/newhfa.js";
import "./js/controls.js";

function onMessage(m) {
  const waiting = m.id !== undefined ? app.pending.get(m.id) : undefined;
  if (waiting) app.pending.delete(m.id);
  switch (m.type) {
    case "welcome":
      setFacts(m.page);
      app.connected = true;
      app.info = m.info;
      setConn(true, "connected");
      $("#scenario-name").textContent = m.info.scenario || m.info.title;
      document.title = `hitab · ${m.info.scenario || m.info.title}`;
      $("#scenario-name").title = m.info.description || "";
      $("#project-path").textContent = m.info.project;
      $("#project-path").title = m.info.project;
      setScene(m.scene);
      setControl(m.you_drive, m.driver);
      fillLevels();
      refreshLibrary();
      status(m.info.description || "connected");
      if (m.info.opening) status(m.info.opening);
      break;
    case "control":
      setControl(m.you_drive, m.driver);
      break;
    case "scene": {
      // A lesson taught in its own world swaps the world under the page (and the whole field comes back
      // with a button): say so, with how many agents it has.
      const before = app.scene;
      setScene(m.scene);
      if (before && before.n !== m.scene.n) {
        status(`the world changed: ${m.scene.n} agent${m.scene.n === 1 ? "" : "s"} now, ${before.n} before: ` +
          (m.lesson ? `${m.lesson} is taught in its own world (Back to the whole field, above the world, leaves it)`
            : "the whole field"));
      }
      break;
    }
    case "ok":
      // What the command caused, every page hears as events; the reply's words are for the rest.
      if (m.text && !m.events) status(m.text);
      if (waiting) waiting.resolve(m);
      break;
    case "pong":
      if (waiting) waiting.resolve(m);
      break;
    case "error":
      status(m.error, "error");
      if (waiting) waiting.reject(new Error(m.error));
      break;
    case "event":
      onEvent(m);
      break;
    default:
      log(`unexpected message ${m.type}`, "error");
  }
}

function onEvent(m) {
  if (m.text) status(m.text, m.event === "error" ? "error" : "", m.event);
  switch (m.event) {
    case "recorded": case "examples":
      soon("examples", refreshExamples, 250);
      soon("hfa", () => refreshHFA(true), 250);
      break;
    case "learned":
      soon("hfa", () => refreshHFA(true), 50);
      if (app.picked) soon("rules", showRules, 80);
      break;
    case "saved":
      soon("library", refreshLibrary, 50);
      soon("hfa", () => refreshHFA(true), 60);
      break;
    case "mode":
      setMode(m.mode);
      hideEpisodeEnd();
      break;
    case "reset":  // a new episode: the last one's end has been said
      hideEpisodeEnd();
      break;
    case "check":  // a check episode ended: said over the world; the cards' "ready" and the library's marks follow
      showEpisodeEnd(m);
      soon("library", refreshLibrary, 50);
      break;
  }
}

const dec = new TextDecoder();
function onFrame(buf) {
  const dv = new DataView(buf);
  const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
  if (magic !== MAGIC) { log(`a frame with an unknown format (${magic})`, "error"); return; }
  const size = dv.getUint32(4, true);
  const head = JSON.parse(dec.decode(new Uint8Array(buf, 8, size)));
  const n = head.n, m = head.m;
  app.robots = new Float32Array(buf, 8 + size, n * RS);
  app.objects = new Float32Array(buf, 8 + size + n * RS * 4, m * OS);
  app.header = head;
  app.dirty = true;
  app.received++;
  onHeader(head);
}

whenLibrary(drawLibrary);
whenLibrary(fillNewForm);
setMode("training");
connect({ onMessage, onFrame });
requestAnimationFrame(draw);
setInterval(() => { if (app.connected) quiet(send("ping")); }, 15000);
