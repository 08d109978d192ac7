// A team on the canvas: who is whose (each agent's role and level-1 coordinator), read from /api/team when a
// frame says it changed, and drawn in a few paths, one per colour, however many agents there are.
//
// Each coordinator is drawn as a diamond at its agents' centre. With few coordinators every agent's link to
// its own is drawn (dashed) and each coordinator is named; with many (a swarm's hundreds) the diamonds are
// small and only the coordinator in focus (the one of the agent under the pointer, else the one trained or
// the trained agent's) is drawn with its links and its name: thousands of links would hide the agents'
// states and cost Chromium a quarter of its frames.
import { app } from "./page.js";
import { api } from "./conn.js";

export const GROUP_COLOURS = ["#1c7ed6", "#e8590c", "#2b8a3e", "#9c36b5", "#c92a2a", "#5f3dc4", "#087f5b", "#d9480f"];
export const groupColour = (g) => GROUP_COLOURS[g % GROUP_COLOURS.length];
/** With at most this many coordinators of level 1, each is named beside its diamond and links are dashed. */
export const NAMED = 24;

let reading = -1;

/** Read who is whose when the frame's version of it is not the one the page has. */
export function followTeam(h) {
  if (h.team_rev === undefined) return;
  if ((app.team && app.team.rev === h.team_rev) || reading === h.team_rev) return;
  reading = h.team_rev;
  api("/api/team").then((t) => { app.team = prepare(t); app.dirty = true; }, () => { reading = -1; });
}

/** The team of the frame shown, once read (null: no team, or facts of another world). */
export function teamOf(h) {
  const t = app.team;
  return t && h && h.team_rev !== undefined && t.n === h.n ? t : null;
}

/** What drawing needs, worked out once per version: the agents by their coordinator's colour and by coordinator. */
function prepare(t) {
  const size = t.group_roles.length, C = GROUP_COLOURS.length;
  const byColour = GROUP_COLOURS.map(() => []), shownByColour = GROUP_COLOURS.map(() => []);
  const count = new Uint32Array(size + 1);
  t.groups.forEach((g, a) => { if (g >= 0) { byColour[g % C].push(a); count[g + 1]++; } });
  const shown = [];
  for (let g = 0; g < size; g++) if (count[g + 1]) { shown.push(g); shownByColour[g % C].push(g); }
  // Each coordinator's agents, side by side: members[start[g] .. start[g + 1]).
  const start = new Uint32Array(size + 1);
  for (let g = 0; g < size; g++) start[g + 1] = start[g] + count[g + 1];
  const members = new Uint32Array(start[size]), fill = start.slice(0, size);
  t.groups.forEach((g, a) => { if (g >= 0) members[fill[g]++] = a; });
  return { ...t, byColour, shown, shownByColour, start, members, hasRoles: t.roles.some((r) => r),
    sx: new Float64Array(size), sy: new Float64Array(size), k: new Uint32Array(size) };
}

/** Each coordinator's spot: the centre of its agents as drawn (X, Y: each agent's place on the canvas). */
export function placeCoordinators(team, X, Y) {
  const { sx, sy, k, groups } = team;
  sx.fill(0); sy.fill(0); k.fill(0);
  for (let a = 0; a < groups.length; a++) {
    const g = groups[a];
    if (g < 0) continue;
    sx[g] += X[a]; sy[g] += Y[a]; k[g] += 1;
  }
  for (const g of team.shown) { sx[g] /= k[g]; sy[g] /= k[g]; }
}

/** The coordinator of level 1 in focus: the pointed agent's, else the one trained, else the trained agent's. */
export function focusOf(team, h) {
  if (app.pointed >= 0 && app.pointed < team.n) return team.groups[app.pointed];
  if (h.level === 1) return h.agent;
  return h.level === 0 && h.agent < team.n ? team.groups[h.agent] : -1;
}

/** With few coordinators, each agent's link to its own, under the agents: one dashed path per colour. */
export function paintLinks(ctx, team, X, Y) {
  if (team.shown.length > NAMED) return;
  ctx.save();
  ctx.globalAlpha = 0.55;
  ctx.lineWidth = 1.2;
  ctx.setLineDash([4, 3]);
  team.byColour.forEach((who, c) => {
    if (!who.length) return;
    ctx.strokeStyle = GROUP_COLOURS[c];
    ctx.beginPath();
    for (const a of who) {
      const g = team.groups[a];
      ctx.moveTo(team.sx[g], team.sy[g]); ctx.lineTo(X[a], Y[a]);
    }
    ctx.stroke();
  });
  ctx.restore();
}

function diamond(ctx, x, y, d) {
  ctx.moveTo(x, y - d); ctx.lineTo(x + d, y); ctx.lineTo(x, y + d); ctx.lineTo(x - d, y); ctx.closePath();
}

function name(ctx, team, g, level, d) {
  const x = team.sx[g], y = team.sy[g];
  const text = `L1 #${g}${team.group_roles[g] ? ` ${team.group_roles[g]}` : ""}: ${level ? level.labels[level.index[g]] : ""}`;
  const tw = ctx.measureText(text).width;
  ctx.fillStyle = "rgba(255,255,255,0.85)"; ctx.fillRect(x + d + 2, y - 8, tw + 6, 15);
  ctx.fillStyle = groupColour(g); ctx.fillText(text, x + d + 5, y + 3);
}

/** The coordinators over the agents: a diamond each, one path per colour; every one named when there are
 * few, else the one in focus (``focus``), drawn last with its links in full. */
export function paintCoordinators(ctx, team, level, focus, X, Y) {
  const few = team.shown.length <= NAMED, d = few ? 7 : 2.5;
  team.shownByColour.forEach((gs, c) => {
    if (!gs.length) return;
    ctx.fillStyle = GROUP_COLOURS[c];
    ctx.beginPath();
    for (const g of gs) diamond(ctx, team.sx[g], team.sy[g], d);
    ctx.fill();
  });
  ctx.font = "11px system-ui, sans-serif";
  if (few) {
    for (const g of team.shown) name(ctx, team, g, level, d);
    return;
  }
  if (focus < 0 || focus >= team.group_roles.length || !team.k[focus]) return;
  const col = groupColour(focus), x = team.sx[focus], y = team.sy[focus];
  ctx.strokeStyle = col; ctx.lineWidth = 1.5;
  ctx.beginPath();
  for (let i = team.start[focus]; i < team.start[focus + 1]; i++) {
    const a = team.members[i];
    ctx.moveTo(x, y); ctx.lineTo(X[a], Y[a]);
  }
  ctx.stroke();
  ctx.fillStyle = col; ctx.strokeStyle = "#fff"; ctx.lineWidth = 1.5;
  ctx.beginPath(); diamond(ctx, x, y, 6); ctx.fill(); ctx.stroke();
  name(ctx, team, focus, level, 6);
}

/** What the hover card says of agent a's place in the team: its role, its coordinator and what that does. */
export function describeMember(team, a, level) {
  const lines = [];
  if (team.roles[a]) lines.push(`role ${team.roles[a]}`);
  const g = team.groups[a];
  if (g >= 0) {
    const role = team.group_roles[g] ? ` (${team.group_roles[g]})` : "";
    lines.push(`coordinator ${g} of level 1${role}: ${level ? level.labels[level.index[g]] : "?"}`);
  }
  return lines;
}
