// The Library tab: the scenario's lessons, trained HFAs (train one), basic behaviours and features.
import { $, el } from "./dom.js";
import { app } from "./page.js";
import { quiet, send } from "./conn.js";
import { refreshLibrary } from "./library.js";
import { prefillNew } from "./newhfa.js";
import { showTab } from "./tabs.js";

function chipLinks(names, cls = "") {
  return names.length ? names.map((n) => el("span", { class: `chip ${cls}`, text: n })) : [el("span", { class: "dim", text: "—" })];
}

function levelText(level) {
  return level > 0 ? `trains the coordinators of level ${level}` : "trains the robots (level 0)";
}

export function drawLibrary() {
  const lib = app.library, box = $("#library");
  // In a team every lesson card says which level it trains: the robots, or the coordinators of a level.
  const teams = lib.templates.some((t) => t.level > 0);
  const lessons = lib.templates.map((t) => {
    // A lesson opens once the behaviours it runs are in the library and taught (an untaught HFA never leaves start).
    const ready = !t.missing.length && !t.untaught.length;
    const go = (own) => (t.exists ? trainLesson(t, own) : startLesson(t, own));
    const btn = el("button", { class: "small primary", disabled: !t.exists && !ready, onclick: () => go(false) },
      t.exists ? "Train again" : "Start lesson");
    // A lesson with a smaller world of its own is taught there only when asked: this button, or the world line's.
    const own = t.own_world ? el("button", {
      class: "small own-world", disabled: !t.exists && !ready, onclick: () => go(true),
      title: "teach it in the lesson's own world (Back to the whole field, over the world, returns)",
    }, t.exists ? "Train in its own world" : "Start in its own world") : null;
    return el("div", { class: "lib-item lesson", dataset: { name: t.name } },
      el("div", { class: "nm" }, t.name + (t.parameters.length ? `(${t.parameters.join(", ")})` : ""),
        t.checks.ready ? el("span", { class: "chip ready", title: checksTitle(t.checks), text: "ready" }) : null),
      el("div", { class: "doc", text: t.doc }),
      teams ? el("div", { class: "level" }, el("span", { class: `chip lv${Math.min(t.level, 4)}`, text: levelText(t.level) })) : null,
      el("div", { class: "meta" }, el("b", { text: "states" }), ...t.states.filter((s) => s.name !== "start").map((s) => el("span", { class: "chip", text: `${s.name}: ${sig(s)}` }))),
      el("div", { class: "meta" }, el("b", { text: "features" }), ...chipLinks(t.features.map(sig))),
      t.missing.length ? el("div", { class: "doc needs", text: `needs ${t.missing.join(", ")} in the library first` })
        : t.untaught.length ? el("div", { class: "doc needs", text: `needs ${t.untaught.join(", ")} taught first (no learned transition yet)` }) : null,
      el("div", { class: "btns" }, btn, own, el("button", { class: "small", onclick: () => prefillNew(t) }, "Edit as new HFA…")));
  });
  const hfas = lib.hfas.map((h) => el("div", { class: "lib-item", dataset: { name: h.name } },
    el("div", { class: "nm", text: h.name + (h.parameters.length ? `(${h.parameters.join(", ")})` : "") }),
    h.doc ? el("div", { class: "doc", text: h.doc }) : null,
    el("div", { class: "meta" }, el("b", { text: "states" }), ...h.states.filter((s) => s.name !== "start").map((s) => el("span", { class: "chip", text: `${s.name}: ${s.signature}` }))),
    el("div", { class: "meta" }, el("b", { text: "features" }), ...chipLinks(h.features)),
    el("div", { class: "meta" }, el("b", { text: "uses" }), ...chipLinks(h.uses), el("b", { text: "used by" }), ...chipLinks(h.used_by)),
    el("div", { class: "meta" }, el("span", { text: `${h.examples} examples` }), el("span", { text: `${h.learned.length} states learned` }),
      checksChip(h.checks)),
    el("div", { class: "btns" }, ...trainControls(h))));
  const basics = lib.basics.map((b) => el("div", {},
    el("code", { text: b.name + (b.parameters.length ? `(${b.parameters.join(", ")})` : "") }), " ",
    el("span", { class: "dim", text: b.doc }),
    b.used_by.length ? el("span", { class: "used" }, " · used by ", ...b.used_by.map((u) => el("span", { class: "chip", text: u }))) : null));
  const feats = lib.features.map((f) => el("div", {},
    el("code", { text: f.name + (f.parameters.length ? `(${f.parameters.join(", ")})` : "") }), " ",
    el("span", { class: "chip", text: f.kind }), " ", el("span", { class: "dim", text: f.doc })));
  box.replaceChildren(
    lessons.length ? el("div", { class: "lib-section" }, el("h4", { text: "Lessons of this scenario" }), ...lessons) : null,
    el("div", { class: "lib-section" }, el("h4", { text: "Trained HFAs" }),
      ...(hfas.length ? hfas : [el("p", { class: "dim", text: "None yet: start a lesson, or define a new HFA." })])),
    el("div", { class: "lib-section" }, el("h4", { text: "Basic behaviours" }), el("div", { class: "basics-list" }, ...basics)),
    el("div", { class: "lib-section" }, el("h4", { text: "Features" }), el("div", { class: "basics-list" }, ...feats)),
    el("div", { class: "lib-section dim small-text", text: `targets in this world: ${lib.targets.join(", ") || "none"}` }));
}

function checksTitle(c) {
  return `${c.passed} check episodes passed, ${c.failed} failed; ${c.in_row} of ${c.needed} in a row`;
}

/** How an HFA fares in its check episodes: never passed one (teach it where it is used), passed some, ready. */
function checksChip(c) {
  if (c.ready) return el("span", { class: "chip ready", title: checksTitle(c), text: "ready" });
  if (!c.passed) return el("span", { class: "chip unchecked", title: checksTitle(c), text: "never passed a check" });
  return el("span", { class: "chip", title: checksTitle(c), text: `${c.passed} checks passed` });
}

function sig(s) {
  const roles = Object.entries(s.roles || {});
  if (roles.length) return roles.map(([r, use]) => `${r} → ${sig(use)}`).join(", ");
  const b = s.behaviour || s.feature;
  const vals = Object.values(s.bindings || {}).map((v) => (typeof v === "string" ? v : v.param));
  return vals.length ? `${b}(${vals.join(", ")})` : b;
}

/** A Train button, with a target to pick for each of the HFA's parameters. */
function trainControls(h) {
  const targets = app.library.targets;
  const picks = h.parameters.map((p) => {
    const sel = el("select", { "aria-label": `${h.name}: target for ${p}` }, ...targets.map((t) => el("option", { value: t, text: t })));
    sel.dataset.param = p;
    return el("label", { class: "small-text" }, `${p} = `, sel);
  });
  const btn = el("button", {
    class: "small primary", onclick: () => {
      const bindings = {};
      for (const lab of picks) { const s = lab.querySelector("select"); bindings[s.dataset.param] = s.value; }
      const lesson = app.library.templates.some((t) => t.name === h.name) ? h.name : undefined;
      quiet(send("train", { name: h.name, bindings, ...(lesson ? { lesson } : {}) }));
    },
  }, h.name === app.hfa ? "Training" : "Train");
  return [...picks, btn];
}

function templateSpec(t) {
  return {
    name: t.name, doc: t.doc, parameters: t.parameters, lesson: t.name,
    states: t.states.filter((s) => s.name !== "start").map((s) => ({ name: s.name, behaviour: s.behaviour, bindings: s.bindings, roles: s.roles || {} })),
    features: t.features.map((f) => ({ feature: f.feature, bindings: f.bindings })),
    bindings: t.bindings,
  };
}

function startLesson(t, own) {
  const spec = { ...templateSpec(t), own_world: own };
  quiet(send("new_hfa", spec).then(() => { refreshLibrary(); showTab("diagram"); }));
}

function trainLesson(t, own) {
  quiet(send("train", { name: t.name, lesson: t.name, bindings: t.bindings, own_world: own }).then(() => showTab("diagram")));
}
