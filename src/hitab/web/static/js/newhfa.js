// The New HFA form: states (behaviours, bindings, a coordinator's roles), features, training bindings.
import { $, el } from "./dom.js";
import { app } from "./page.js";
import { quiet, send } from "./conn.js";
import { refreshLibrary } from "./library.js";
import { showTab } from "./tabs.js";

const form = $("#new-form");

/** The level of the team the form defines an HFA for (0: the robots), in a team; null: no team. */
function formLevel() {
  const sel = $("#new-level");
  return sel.hidden || sel.value === "" ? null : Number(sel.value);
}

/** Whether a behaviour of level lv can be a state of an HFA for level L: the robots' own (L = 0); a
 * coordinator's own team behaviours, or its children's behaviours, which it commands (L > 0). */
function usableState(lv, basic, L) {
  if (L === null || lv === null || lv === undefined) return true;
  return L === 0 ? lv === 0 : lv === L - 1 || (basic && lv === L);
}

/** Whether a feature of level lv can be read at level L: sensors by the robots, team features by their level. */
function usableFeature(lv, L) {
  return L === null || lv === null || lv === undefined || lv === L;
}

function behaviourOptions() {
  const lib = app.library, L = formLevel();
  const groups = [
    ["basic behaviours", lib.basics.filter((b) => usableState(b.level, true, L)).map((b) => [b.name, b.parameters])],
    ["trained HFAs", lib.hfas.filter((h) => usableState(h.level, false, L)).map((h) => [h.name, h.parameters])],
    ["flags", [["done", []], ["failed", []]]],
  ];
  return groups.filter(([, items]) => items.length);
}

function paramsOf(name) {
  const lib = app.library;
  const b = lib.basics.find((x) => x.name === name) || lib.hfas.find((x) => x.name === name);
  return b ? b.parameters : [];
}

function newParams() {
  return $("#new-params").value.split(/[\s,]+/).map((s) => s.trim()).filter(Boolean);
}

/** A select of what a parameter can be bound to: a world target, or a parameter of the new HFA. */
function bindingSelect(label, value) {
  const opts = app.library.targets.map((t) => el("option", { value: `t:${t}`, text: t }));
  const ps = newParams().map((p) => el("option", { value: `p:${p}`, text: `parameter ${p}` }));
  const sel = el("select", { "aria-label": label }, ...opts, ...ps);
  if (value !== undefined) sel.value = typeof value === "string" ? `t:${value}` : `p:${value.param}`;
  return sel;
}

function readBinding(sel) {
  const v = sel.value;
  return v.startsWith("p:") ? { param: v.slice(2) } : v.slice(2);
}

/** A behaviour from the library and a binding for each of its parameters; read() gives both. */
function behaviourPicker(label, behaviour, bindings) {
  const beh = el("select", { "aria-label": label }, ...behaviourOptions().map(([g, items]) =>
    el("optgroup", { label: g }, ...items.map(([n, ps]) => el("option", { value: n, text: ps.length ? `${n}(${ps.join(", ")})` : n })))));
  if (behaviour && ![...beh.options].some((o) => o.value === behaviour)) {
    const lib = app.library;
    const known = lib.basics.some((b) => b.name === behaviour) || lib.hfas.some((h) => h.name === behaviour);
    beh.append(el("option", { value: behaviour, text: `${behaviour} (${known ? "another level's" : "not in the library yet"})` }));
  }
  if (behaviour) beh.value = behaviour;
  const binds = el("span", { class: "binds" });
  const fill = (values) => {
    binds.replaceChildren(...paramsOf(beh.value).map((p) => {
      const s = bindingSelect(`${p} of ${beh.value}`, values ? values[p] : undefined);
      s.dataset.param = p;
      return el("label", {}, `${p}=`, s);
    }));
  };
  beh.addEventListener("change", () => fill());
  fill(bindings);
  const read = () => ({
    behaviour: beh.value,
    bindings: Object.fromEntries([...binds.querySelectorAll("select")].map((s) => [s.dataset.param, readBinding(s)])),
  });
  return { beh, binds, read };
}

function stateRow(spec = {}) {
  const name = el("input", { class: "nm", placeholder: "state name", value: spec.name || "", "aria-label": "state name", required: true });
  const pick = behaviourPicker("behaviour", spec.behaviour, spec.bindings);
  // A coordinator's state may give each role of its children its own behaviour (a heterogeneous team).
  const roles = el("div", { class: "roles" });
  const addRole = (role = "", use = {}) => roles.append(roleRow(role, use));
  for (const [r, use] of Object.entries(spec.roles || {})) addRole(r, use);
  const row = el("div", { class: "state-row" }, name, pick.beh, pick.binds,
    el("button", { type: "button", class: "small", title: "give a role of the children its own behaviour in this state",
      onclick: () => addRole() }, "+ role"),
    el("button", { type: "button", class: "small", title: "remove this state", onclick: () => row.remove() }, "×"),
    roles);
  row.read = () => ({
    name: name.value.trim(), ...pick.read(),
    roles: Object.fromEntries([...roles.children].map((r) => r.read()).filter(([r]) => r)),
  });
  return row;
}

function roleRow(role, use) {
  const name = el("input", { class: "nm", placeholder: "role", value: role, "aria-label": "role name" });
  const pick = behaviourPicker("behaviour of the role", use.behaviour, use.bindings);
  const row = el("div", { class: "role-row" }, "role ", name, " runs ", pick.beh, pick.binds,
    el("button", { type: "button", class: "small", title: "remove this role", onclick: () => row.remove() }, "×"));
  row.read = () => [name.value.trim(), pick.read()];
  return row;
}

function featureRow(spec = {}) {
  const lib = app.library, L = formLevel();
  const usable = lib.features.filter((x) => usableFeature(x.level, L) || x.name === spec.feature);
  const f = el("select", { "aria-label": "feature" }, ...usable.map((x) =>
    el("option", { value: x.name, text: x.parameters.length ? `${x.name}(${x.parameters.join(", ")})` : x.name, title: x.doc })));
  if (spec.feature) f.value = spec.feature;
  const binds = el("span", { class: "binds" });
  const fill = (values) => {
    const ps = (lib.features.find((x) => x.name === f.value) || { parameters: [] }).parameters;
    binds.replaceChildren(...ps.map((p) => {
      const s = bindingSelect(`${p} of ${f.value}`, values ? values[p] : undefined);
      s.dataset.param = p;
      return el("label", {}, `${p}=`, s);
    }));
  };
  f.addEventListener("change", () => fill());
  fill(spec.bindings);
  const row = el("div", { class: "state-row" }, f, binds,
    el("button", { type: "button", class: "small", title: "remove this feature", onclick: () => row.remove() }, "×"));
  row.read = () => ({
    feature: f.value,
    bindings: Object.fromEntries([...binds.querySelectorAll("select")].map((s) => [s.dataset.param, readBinding(s)])),
  });
  return row;
}

/** In a team, the form says which level its HFA is for and offers only what that level can use. */
function fillLevelPick(level) {
  const sel = $("#new-level"), levels = (app.info && app.info.levels) || 1;
  const row = $("#new-level-row");
  row.hidden = levels < 2;
  sel.hidden = levels < 2;
  if (levels < 2) return;
  if (sel.options.length !== levels) {
    sel.replaceChildren(...Array.from({ length: levels }, (_, i) =>
      el("option", { value: String(i), text: i ? `the coordinators of level ${i}` : "the robots (level 0)" })));
  }
  sel.value = String(level);
}

function refilter() {
  for (const row of [...$("#new-states").children, ...$("#new-features").children]) {
    const spec = row.read();
    row.replaceWith(spec.behaviour !== undefined ? stateRow(spec) : featureRow(spec));
  }
}
$("#new-level").addEventListener("change", refilter);

/** The level the trainer trains changed: a form not filled from a lesson follows it. */
export function followLevel(level) {
  const sel = $("#new-level");
  if (sel.hidden || $("#new-lesson").value || sel.value === String(level)) return;
  sel.value = String(level);
  refilter();
}

export function fillNewForm() {
  if (form.dataset.ready) return;
  form.dataset.ready = "1";
  fillLevelPick(app.header ? app.header.level : 0);
  $("#new-states").replaceChildren(stateRow());
  $("#new-features").replaceChildren(featureRow({ feature: "done" }));
  fillTrainBindings();
}

function fillTrainBindings() {
  const box = $("#new-bindings");
  const prev = Object.fromEntries([...box.querySelectorAll("select")].map((s) => [s.dataset.param, s.value]));
  box.replaceChildren(...newParams().map((p) => {
    const s = el("select", { "aria-label": `train with ${p} =` }, ...app.library.targets.map((t) => el("option", { value: t, text: t })));
    s.dataset.param = p;
    if (prev[p]) s.value = prev[p];
    return el("label", { class: "small-text" }, `train with ${p} = `, s);
  }));
}
$("#new-params").addEventListener("change", () => {
  for (const row of [...$("#new-states").children, ...$("#new-features").children]) {
    const spec = row.read();
    row.replaceWith(spec.behaviour !== undefined ? stateRow(spec) : featureRow(spec));
  }
  fillTrainBindings();
});

export function prefillNew(t) {
  form.dataset.ready = "1";
  $("#new-name").value = t.name;
  $("#new-params").value = t.parameters.join(", ");
  $("#new-lesson").value = t.name;
  fillLevelPick(t.level || 0);
  $("#new-states").replaceChildren(...t.states.filter((s) => s.name !== "start").map((s) => stateRow(s)));
  $("#new-features").replaceChildren(...t.features.map((f) => featureRow(f)));
  fillTrainBindings();
  for (const s of $("#new-bindings").querySelectorAll("select")) if (t.bindings[s.dataset.param]) s.value = t.bindings[s.dataset.param];
  showTab("new");
}

$("#new-add-state").addEventListener("click", () => $("#new-states").append(stateRow()));
$("#new-add-feature").addEventListener("click", () => $("#new-features").append(featureRow()));
form.addEventListener("submit", (ev) => {
  ev.preventDefault();
  const spec = {
    name: $("#new-name").value.trim(),
    parameters: newParams(),
    states: [...$("#new-states").children].map((r) => r.read()),
    features: [...$("#new-features").children].map((r) => r.read()),
    bindings: Object.fromEntries([...$("#new-bindings").querySelectorAll("select")].map((s) => [s.dataset.param, s.value])),
  };
  const lesson = $("#new-lesson").value;
  if (lesson && lesson === spec.name) spec.lesson = lesson;
  // An HFA for another level than the one selected is trained on that level's first unit.
  const L = formLevel();
  const there = L === null || spec.lesson || !app.header || app.header.level === L
    ? Promise.resolve() : send("select", { level: L, index: 0 });
  quiet(there.then(() => send("new_hfa", spec)).then(() => {
    form.dataset.ready = "";
    form.reset();
    $("#new-lesson").value = "";
    fillNewForm();
    refreshLibrary();
    showTab("diagram");
  }));
});
