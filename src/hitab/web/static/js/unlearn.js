// The Why tab: after a correction, the examples behind the wrong decision (features, distance, level, the verdict
// on each and why) with an Unlearn button and, for legitimate exceptions, a confirmation; "why?" for the decision
// the trained HFA makes now, and the examples behind it.
import { $, el, fmtNum } from "./dom.js";
import { app, status } from "./page.js";
import { api, quiet, send } from "./conn.js";
import { showTab } from "./tabs.js";

function featureList(f) {
  return Object.entries(f || {}).map(([k, v]) => `${k}=${v === null ? "—" : fmtNum(v)}`);
}

function featureText(f) { return featureList(f).join(", "); }

// In a row, one feature a line: a narrow column then breaks between features, not inside their names.
function featureCell(f) {
  return el("td", { class: "feats", title: featureText(f) }, ...featureList(f).map((t) => el("div", { text: t })));
}

// Which HFA the example belongs to and, when it is not the trained agent's own decision, why it is blamed;
// a child's example also names the child and its level.
function levelText(r) {
  if (r.level_kind === "own-transition") return r.hfa;
  const who = r.level_kind === "child-flag" && r.agent !== null && r.agent !== undefined
    ? `, child ${r.agent} of level ${r.level}` : "";
  return `${r.hfa} (${r.level_kind.replace(/-/g, " ")}${who})`;
}

// The reason a verdict rests on: the last of the finding's reasons says it; the others are in the tooltip.
function reasonText(r) {
  const rs = r.reasons || [];
  return rs.length ? rs[rs.length - 1] : r.why;
}

function verdictCell(r) {
  const v = r.verdict || "";
  if (v !== "exception") return el("td", { class: "verdict", text: v || "—" });
  const box = el("input", { type: "checkbox", class: "confirm", dataset: { id: r.id },
    title: "take it out although the evidence keeps it", onchange: updateConfirm });
  return el("td", { class: "verdict" }, el("label", {}, box, " exception"));
}

function exampleRows(list, judged) {
  return list.map((r) => {
    const cells = [
      el("td", { text: r.id }), el("td", { class: "tr", text: `${r.from} → ${r.to}` }),
      featureCell(r.features), el("td", { text: fmtNum(r.distance) }),
      el("td", { class: "level", text: levelText(r) })];
    if (judged) cells.push(verdictCell(r));
    const all = [r.why, ...(r.reasons || [])].join("; ");
    cells.push(el("td", { class: "why", text: judged ? reasonText(r) : r.why, title: all }));
    return el("tr", { class: [r.noise ? "noise" : "", r.verdict === "exception" ? "exception" : ""].join(" ").trim(),
      dataset: { id: r.id } }, ...cells);
  });
}

const HEAD = ["#", "from → to", "features", "distance", "level", "why"];
const JUDGED = ["#", "from → to", "features", "distance", "level", "verdict", "reason"];

function confirmed() {
  return [...document.querySelectorAll("#suspects input.confirm:checked")].map((b) => Number(b.dataset.id));
}

function updateConfirm() {
  const n = confirmed().length;
  const b = $("#btn-confirm");
  b.disabled = !n;
  b.textContent = n ? `Unlearn ${n} confirmed` : "Confirm exceptions to unlearn";
}

/** Show what unlearning found for a correction (a dry run until Unlearn is pressed). */
export function showSuspects(rep) {
  app.suspects = rep;
  $("#suspects-empty").hidden = true;
  $("#suspects-box").hidden = false;
  $("#suspects-head").textContent = `Correction #${rep.correction}: ${rep.summary}`;
  $("#suspects-why").textContent = rep.why;
  $("#suspects-fault").textContent = rep.fault.why;
  $("#suspects-reasons").textContent = rep.reasons.slice(1).join(" ");
  $("#suspects thead").replaceChildren(el("tr", {}, ...JUDGED.map((h) => el("th", { text: h }))));
  $("#suspects tbody").replaceChildren(...exampleRows(rep.suspects, true));
  const n = rep.unlearned.length;
  const b = $("#btn-unlearn");
  b.disabled = !n || rep.applied;
  b.textContent = rep.applied ? `Unlearned ${n}` : n ? `Unlearn ${n} example${n === 1 ? "" : "s"}` : "Nothing to unlearn";
  b.title = n ? "" : rep.why;
  $("#btn-confirm").hidden = !(rep.exceptions && rep.exceptions.length);
  updateConfirm();
  $("#why-count").textContent = rep.suspects.length ? String(rep.suspects.length) : "";
}

export async function showWhy() {
  let doc;
  try { doc = await api("/api/why"); } catch (e) { status(`why: ${e.message}`, "error"); return; }
  $("#why-head").textContent = `${doc.hfa} in ${doc.state} chooses ${doc.choice} now` +
    (doc.method === "none" ? "" : ` (${doc.method}: ${doc.region})`);
  $("#why-fed").textContent = doc.fed_by || "";
  $("#why-fed").hidden = !doc.fed_by;
  $("#why-features").textContent = featureText(doc.features);
  $("#why-examples thead").replaceChildren(el("tr", {}, ...HEAD.map((h) => el("th", { text: h }))));
  $("#why-examples tbody").replaceChildren(...exampleRows(doc.examples, false));
  showTab("why");
}

/** Called with the reply to a correction: it carries what unlearning would take out (the Why tab's count says so). */
export function onCorrected(reply) {
  if (!reply || !reply.suspects) return;
  showSuspects(reply.suspects);
  if (reply.suspects.unlearned.length && !reply.suspects.applied) {
    status(`${reply.suspects.summary}: see the Why tab`);
  }
}

async function unlearn(confirm) {
  const rep = app.suspects;
  if (!rep) return;
  try {
    const m = await send("unlearn", confirm.length ? { correction: rep.correction, confirm } : { correction: rep.correction });
    if (m.unlearn) showSuspects(m.unlearn);
  } catch { /* the error is on the status line */ }
}

$("#btn-unlearn").addEventListener("click", () => unlearn([]));
$("#btn-confirm").addEventListener("click", () => unlearn(confirmed()));
$("#btn-restore").addEventListener("click", () => quiet(send("restore")));
$("#btn-why").addEventListener("click", showWhy);
$("#btn-why-refresh").addEventListener("click", showWhy);
