// What the page draws by that Python defines: the flag behaviours, the colours a scene names
// (hitab.model.scene.PALETTE) and the binary frame's layout. The server sends them in its welcome
// (hitab.web.frames.page_facts); until then nothing is drawn, so the page keeps no copy of its own.

export const FLAGS = new Set();
/** The colours a scene may name, by name. */
export const PALETTE = {};
export let MAGIC = "";
/** Floats per robot and per object in a frame, and where each column sits in them. */
export let RS = 0, OS = 0;
export let RX = 0, RY = 0, RH = 0, RL = 0, RF = 0;
export let OX = 0, OY = 0, OV = 0;
/** Bits of a robot's flags column. */
export let CARRYING = 0, BUMPED = 0;

function at(columns, name) {
  const i = columns.indexOf(name);
  if (i < 0) throw new Error(`the server's frame has no column ${name} (it has ${columns.join(", ")})`);
  return i;
}

export function setFacts(page) {
  FLAGS.clear();
  for (const f of page.flags) FLAGS.add(f);
  for (const k of Object.keys(PALETTE)) delete PALETTE[k];
  Object.assign(PALETTE, page.palette);
  const f = page.frame, r = f.robot_columns, o = f.object_columns;
  MAGIC = f.magic;
  RS = r.length; OS = o.length;
  RX = at(r, "x"); RY = at(r, "y"); RH = at(r, "heading"); RL = at(r, "label"); RF = at(r, "flags");
  OX = at(o, "x"); OY = at(o, "y"); OV = at(o, "value");
  CARRYING = f.flag_carrying; BUMPED = f.flag_bumped;
}
