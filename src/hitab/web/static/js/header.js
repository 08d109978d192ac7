// What each frame's header says: the HUD, the mode, the agent and level trained, features, coordinators.
import { $, el, fmt } from "./dom.js";
import { app } from "./page.js";
import { quiet, send } from "./conn.js";
import { refreshExamples } from "./examples.js";
import { highlight, refreshHFA } from "./hfa.js";
import { followLevel } from "./newhfa.js";
import { followTeam } from "./team.js";

export function setControl(youDrive, driver) {
  app.youDrive = youDrive;
  app.driver = driver;
  const badge = $("#drive-badge");
  badge.textContent = youDrive ? "driving" : "watching";
  badge.classList.toggle("drive", youDrive);
  badge.title = youDrive ? "this page drives the session" : "another page drives; this one watches";
  $("#take-control").hidden = youDrive;
  document.body.classList.toggle("watching", !youDrive);
}

/** Set what changed only: a write of the same value still costs the page a style pass, many times a second. */
function setText(node, text) { if (node.textContent !== text) node.textContent = text; }
function setHidden(node, hidden) { if (node.hidden !== hidden) node.hidden = hidden; }

export function onHeader(h) {
  $("#hud-tick").textContent = `tick ${h.tick}`;
  setText($("#hud-episode"), `episode ${h.episode}`);
  if (h.paused !== app.paused) {
    app.paused = h.paused;
    $("#pause-label").textContent = h.paused ? "Run" : "Pause";
    $("#pause-ico").textContent = h.paused ? "▶" : "❚❚";
  }
  if (document.activeElement !== $("#speed") && Number($("#speed").value) !== h.tps) {
    $("#speed").value = String(h.tps);
    $("#speed-out").textContent = fmt(h.tps);
  }
  if (document.activeElement !== $("#auto-next")) $("#auto-next").checked = h.auto_next !== null;
  app.autoNext = h.auto_next;
  if (h.mode !== app.mode) setMode(h.mode);
  if (h.hfa !== app.hfa) {
    app.hfa = h.hfa;
    $("#hfa-name").textContent = h.hfa || "nothing yet";
    setMode(h.mode);
    for (const id of ["#btn-undo", "#btn-redo", "#btn-save", "#mode-training", "#mode-testing"]) $(id).disabled = !h.hfa;
    app.picked = null;
    $("#rules").textContent = "";
    $("#rules-state").textContent = "click a state";
    refreshHFA(true);
    refreshExamples();
  }
  const pick = $("#classifier-select");
  pick.disabled = !h.hfa;
  if (document.activeElement !== pick && h.classifier && pick.value !== h.classifier) pick.value = h.classifier;
  const who = h.level ? `coordinator ${h.agent} (level ${h.level})` : `agent ${h.agent}`;
  setText($("#agent-line"), h.hfa ? `on ${who}` : who);
  if (document.activeElement !== $("#agent-select")) $("#agent-select").value = String(h.agent);
  if (Number($("#level-select").value || 0) !== h.level) $("#level-select").value = String(h.level);
  if (h.level !== app.lastLevel) { app.lastLevel = h.level; followLevel(h.level); }
  highlight(h);
  showChecks(h.checks);
  showSupport(h.support);
  showFeatures(h.features || {});
  showCoordinators(h);
  followTeam(h);
  showWorld(h.world, h.n);
}

/** Which world the page shows: a lesson's own smaller one (a button back to the whole field), or the whole
 * one while a lesson that has its own world is trained (a button into it). */
function showWorld(w, n) {
  const bar = $("#world-bar");
  const show = !!w && (w.lesson !== null || w.own !== null);
  setHidden(bar, !show);
  if (!show) return;
  const own = w.lesson !== null, agents = `${n} agent${n === 1 ? "" : "s"}`;
  const where = own ? `${w.lesson}'s own world, ${agents} (a lesson is taught in a world of its own)`
    : `the whole field, ${agents}`;
  if ($("#world-where").textContent !== where) $("#world-where").textContent = where;
  const btn = $("#world-switch");
  const label = own ? "Back to the whole field" : `Teach in ${w.own}'s own world`;
  if (btn.textContent !== label) btn.textContent = label;
  if (btn.dataset.own !== (own ? "0" : "1")) btn.dataset.own = own ? "0" : "1";
  bar.classList.toggle("own", own);
}

$("#world-switch").addEventListener("click", () =>
  quiet(send("world", { own: $("#world-switch").dataset.own === "1" })));

export function setMode(mode) {
  app.mode = mode;
  $("#mode-training").classList.toggle("on", mode === "training");
  $("#mode-testing").classList.toggle("on", mode === "testing");
  document.body.classList.toggle("testing", mode === "testing");
  // While testing, choosing another classifier relearns at once (the server does); while training, at the switch.
  $("#classifier-note").textContent = mode === "testing" ? "relearns at once when changed" : "learns at the next switch to testing";
  const hint = $("#hint");
  hint.classList.toggle("testing", mode === "testing");
  if (!app.hfa) hint.textContent = "Pick a lesson in the Library, or define a new HFA.";
  else if (mode === "testing") hint.textContent = "Testing: the learned HFA runs on its own. Press a state's key to correct it (back to training). T: training.";
  else hint.textContent = "Training: press a state's key whenever the agent should change what it does. T: test what it learned.";
}

/** A check episode's end over the world: succeeded or failed and why, the counts, and what comes next. */
export function showEpisodeEnd(m) {
  const box = $("#episode-end");
  const c = m.checks, judged = c.passed + c.failed;
  box.replaceChildren(
    el("b", { text: m.succeeded ? "✓ Succeeded" : "✗ Failed" }), ` ${m.hfa}: ${m.why}`, el("br"),
    `${c.passed} of ${judged} check episodes passed; ${c.ready ? "ready" : `${c.in_row} of ${c.needed} in a row`}`,
    el("br"), m.next_in !== null && !app.paused ? `next episode in ${m.next_in} s` : "R: next episode");
  box.className = `episode-end ${m.succeeded ? "ok" : "bad"}`;
  box.hidden = false;
  clearTimeout(endTimer);
  endTimer = setTimeout(hideEpisodeEnd, 8000);  // with no next episode coming by itself, it fades after a while
}

let endTimer = 0;
export function hideEpisodeEnd() {
  clearTimeout(endTimer);
  $("#episode-end").hidden = true;
}

/** The lesson's check episodes: how many in a row succeeded, and "ready" when its stopping rule holds. */
function showChecks(c) {
  const line = $("#check-line");
  setHidden(line, !c);
  if (!c) return;
  const all = `${c.passed} passed in all`;
  const text = c.ready ? `Ready: ${c.in_row} check episodes in a row succeeded (${all}).`
    : `Check episodes: ${c.in_row} of ${c.needed} in a row succeeded (${all})` +
      (c.running ? "; this episode is one." : app.mode !== "testing" ? "."
        : app.autoNext !== null ? "; the next episode starts by itself." : "; R starts the next one.");
  if (line.textContent !== text) line.textContent = text;
  line.classList.toggle("ready", c.ready);
}

/** While testing: what the running state decides now, and how many examples (or how sure) it rests on. */
function showSupport(sp) {
  const line = $("#support-line");
  setHidden(line, !sp);
  if (!sp) return;
  const move = sp.choice === sp.state ? `${sp.state}: stays` : `${sp.state} → ${sp.choice}`;
  const pct = sp.confidence === null ? "" : `${Math.round(sp.confidence * 100)}%`;
  let text;
  if (sp.how === "stays") text = `${move} (no examples from ${sp.state} yet)`;
  else if (sp.how === "rules") text = `${move} (by rules, not examples)`;
  else if (sp.cases === null) text = `${move}, ${pct} sure`;
  else {
    const n = Number.isInteger(sp.cases) ? String(sp.cases) : sp.cases.toFixed(1);
    text = `${move}: ${n} example${sp.cases === 1 ? "" : "s"} in its leaf, ${pct} of them say so`;
  }
  if (sp.thin) text += " — little behind it: teach here";
  if (line.textContent !== text) line.textContent = text;
  line.classList.toggle("thin", sp.thin);
  const title = `what ${sp.hfa}'s learned transition from ${sp.state} decides at this tick, and on how much it rests`;
  if (line.title !== title) line.title = title;
}

function showFeatures(f) {
  const body = $("#features tbody");
  const keys = Object.keys(f);
  if (body.dataset.keys !== keys.join("|")) {
    body.replaceChildren(...keys.map((k) => el("tr", { dataset: { col: k } }, el("td", { text: k }), el("td"))));
    body.dataset.keys = keys.join("|");
  }
  for (const tr of body.children) {
    const v = f[tr.dataset.col];
    const td = tr.lastChild;
    const text = v === null || v === undefined ? "—" : (Number.isInteger(v) ? String(v) : Math.abs(v) >= 1 ? v.toFixed(2) : v.toPrecision(2));
    if (td.textContent !== text) td.textContent = text;
    tr.classList.toggle("on", v === 1);
  }
}

const MANY = 24; // coordinators a level shows one by one; above that, by state

function showCoordinators(h) {
  const box = $("#coordinators");
  const levels = h.levels || [];
  if (!levels.length) { setHidden(box, true); return; }
  setHidden(box, false);
  const want = []; // one chip each: {id, lv, a, text, on}
  const name = (lv, a, label) => (levels.length > 1 ? `L${lv} #${a} ${label}` : `#${a} ${label}`);
  levels.forEach((lv, i) => {
    if (lv.n > MANY) {
      // A big level (a swarm's): one chip per state, with how many coordinators are in it, in the order of
      // the level's states; a click trains the first of them (any other by number, below).
      const first = new Map(), count = new Map();
      for (let a = 0; a < lv.n; a++) {
        const label = lv.labels[lv.index[a]];
        if (!first.has(label)) first.set(label, a);
        count.set(label, (count.get(label) || 0) + 1);
      }
      for (const label of lv.labels) {
        if (!first.has(label)) continue;
        const a = first.get(label);
        const on = h.level === i + 1 && lv.labels[lv.index[h.agent]] === label;
        want.push({ id: `${i + 1}:${label}`, lv: i + 1, a, text: `${name(i + 1, a, label)} ×${count.get(label)}`, on });
      }
      return;
    }
    for (let a = 0; a < lv.n; a++) {
      const label = lv.labels[lv.index[a]];
      want.push({ id: `${i + 1}:#${a}`, lv: i + 1, a, text: name(i + 1, a, label), on: h.level === i + 1 && h.agent === a });
    }
  });
  // Chips are updated in place, never rebuilt while they run: a click always lands on the chip it aimed at.
  if (!box.firstElementChild || !box.firstElementChild.classList.contains("label")) {
    box.replaceChildren(el("span", { class: "label", text: "Coordinators" }));
  }
  const have = new Map([...box.querySelectorAll("button.chip")].map((b) => [b.dataset.id, b]));
  let prev = box.firstElementChild;
  for (const c of want) {
    let b = have.get(c.id);
    if (b) have.delete(c.id);
    else {
      b = el("button", { class: "chip link", dataset: { id: c.id } });
      const chip = b;
      b.addEventListener("click", () => quiet(send("select", { level: Number(chip.dataset.level), index: Number(chip.dataset.index) })));
    }
    if (b.dataset.level !== String(c.lv)) b.dataset.level = String(c.lv);
    if (b.dataset.index !== String(c.a)) b.dataset.index = String(c.a);
    if (b.textContent !== c.text) b.textContent = c.text;
    const title = `train coordinator ${c.a} of level ${c.lv}`;
    if (b.title !== title) b.title = title;
    b.classList.toggle("on", c.on);
    if (prev.nextElementSibling !== b) prev.after(b);
    prev = b;
  }
  for (const b of have.values()) b.remove();
}

export function fillLevels() {
  const sel = $("#level-select");
  const levels = (app.info && app.info.levels) || 1;
  sel.replaceChildren(...Array.from({ length: levels }, (_, i) =>
    el("option", { value: String(i), text: i === 0 ? "agents" : `coordinators (level ${i})` })));
  $("#select-row").classList.toggle("single", levels === 1 && app.info.agents === 1);
  const pick = $("#classifier-select");
  const names = (app.info && app.info.classifiers) || ["c45"];
  if (pick.options.length !== names.length) {
    pick.replaceChildren(...names.map((n) => el("option", { value: n, text: n })));
  }
}

$("#classifier-select").addEventListener("change", () => {
  quiet(send("classifier", { name: $("#classifier-select").value }));
});

$("#level-select").addEventListener("change", () => {
  quiet(send("select", { level: Number($("#level-select").value), index: 0 }));
});
$("#agent-select").addEventListener("change", () => {
  quiet(send("select", { level: Number($("#level-select").value || 0), index: Number($("#agent-select").value) }));
});
