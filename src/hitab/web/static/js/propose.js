// A correction at the level at fault. While testing, a state's key sends the correction with "propose": the
// server records it at once when the fault is the trained HFA's; when it is a sub-behaviour's (one that raised
// done too early or never raised it), the server records nothing, pauses the world and answers with the
// proposal. The page shows it with its reason: Enter (or its button) records the correction there, Esc (or
// the other button) keeps it at the level being taught; the world runs again if it was running.
import { $, el } from "./dom.js";
import { app } from "./page.js";
import { quiet, send } from "./conn.js";
import { onCorrected } from "./unlearn.js";

let open = null; // the proposal shown: { pressed, proposal, resume }

/** Whether a proposal waits for the demonstrator's answer. */
export function proposing() { return open !== null; }

function correct(fields, resume) {
  send("correct", fields).then(onCorrected, () => {}).finally(() => { if (resume) quiet(send("resume")); });
}

/** A state's key pressed while testing: correct at once at this level, or show where the fault is. */
export async function correctOrPropose(pressed) {
  if (open) return;
  let reply;
  try { reply = await send("correct", { state: pressed, propose: true }); } catch { return; }
  const p = reply.proposal;
  if (!p) { onCorrected(reply); return; }
  open = { pressed, proposal: p, resume: Boolean(reply.paused) };
  $("#proposal-text").textContent = `The mistake looks like ${p.hfa}'s (level ${p.level}): ${p.why}.`;
  $("#proposal-accept").replaceChildren(`Correct ${p.hfa}: ${p.state} `, el("kbd", { text: "Enter" }));
  $("#proposal-keep").replaceChildren(`Keep it in ${app.hfa}: ${pressed} `, el("kbd", { text: "Esc" }));
  $("#proposal").hidden = false;
}

/** Answer the proposal shown: accept it (at its level) or keep the correction where it was pressed. */
export function answer(accept) {
  if (!open) return;
  const { pressed, proposal: p, resume } = open;
  open = null;
  $("#proposal").hidden = true;
  correct(accept ? { state: p.state, level: p.level } : { state: pressed }, resume);
}

$("#proposal-accept").addEventListener("click", () => answer(true));
$("#proposal-keep").addEventListener("click", () => answer(false));
