"""``hitab demo swarm-forage``: teach the swarm bottom-up through ``Session``, then race it against the hand-coded swarm.

The scripted ``Demonstrator`` teaches every lesson of the hierarchy's
curriculum (foragers first, then each level of coordinators), exactly as a
person at the trainer would. The learned swarm then runs on fresh fields
beside the hand-coded one (same seeds, same ticks), and the report gives
examples per HFA and per level, boxes and weight collected over time for
both, and their ratio. ``plot`` draws the curves; ``gif`` animates the
learned swarm on the first field.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hitab.model.runtime import Runtime
from hitab.teach.demonstrator import Demonstrator
from hitab.teach.projectlib import open_scenario_project
from hitab.teach.session import Session

__all__ = ["format_swarm_report", "plot_swarm", "render_swarm_gif", "run_swarm_demo", "teach_swarm"]


def teach_swarm(hierarchy: str, *, seed: int = 0, project: str | Path | None = None,
                progress: Callable[[str], None] | None = None,
                **demonstrator: Any) -> tuple[Session, dict[str, Any], Any]:
    """Teach hierarchy ``hierarchy``'s curriculum; the session (its library holds the learned swarm) and the counts.

    ``demonstrator`` are settings of the ``Demonstrator`` (``**CLASSIC`` for the first experiments' protocol).
    """
    from hitab.scenarios.swarm_forage import SwarmForageScenario

    sc = SwarmForageScenario(hierarchy)
    if project is None:
        tmp = tempfile.mkdtemp(prefix="hitab-swarm-")
        project = Path(tmp) / f"swarm-{hierarchy}.hitab"
    session = Session(open_scenario_project(project, sc), sc.make_world(seed), basics=sc.library(), seed=seed)
    sc.prepare_session(session)
    t0 = time.perf_counter()
    teacher = Demonstrator(sc, seed=seed, progress=progress, **demonstrator)
    results = teacher.teach(session)
    level = {les.name: les.level for les in sc.curriculum}
    per_level: dict[str, int] = {}
    for r in results:
        key = f"level {level[r.hfa]}"
        per_level[key] = per_level.get(key, 0) + r.examples
    counts = {
        "examples": sum(r.examples for r in results),
        "examples_per_level": per_level,
        "per_hfa": {r.hfa: r.as_dict() for r in results},
        "all_learned": all(r.learned for r in results),
        "teaching_seconds": round(time.perf_counter() - t0, 1),
    }
    return session, counts, sc


def run_swarm_demo(
    hierarchy: str = "L4",
    *,
    seed: int = 0,
    episodes: int = 1,
    ticks: int | None = None,
    every: int = 50,
    project: str | Path | None = None,
    plot: str | Path | None = None,
    gif: str | Path | None = None,
    gif_every: int = 10,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Teach, then run the learned and the hand-coded swarm on ``episodes`` fresh fields; a JSON-able report."""
    from hitab.scenarios.swarm_baseline import run_baseline

    if episodes < 1:
        raise ValueError(f"the swarm demo needs at least one episode. Got episodes={episodes}.")
    session, counts, sc = teach_swarm(hierarchy, seed=seed, project=project, progress=progress)
    limit = int(ticks or sc.max_ticks)
    learned, hand = [], []
    t0 = time.perf_counter()
    for i in range(episodes):
        s = 1_000_000 + seed * 1000 + i
        if progress is not None:
            progress(f"field {i + 1}/{episodes}: the learned swarm")
        learned.append(sc.run(session.library, s, ticks=limit, every=every))
        if progress is not None:
            progress(f"field {i + 1}/{episodes}: the hand-coded swarm")
        hand.append(run_baseline(hierarchy, s, ticks=limit, every=every))
    boxes_l = [r["boxes"][-1] for r in learned]
    boxes_h = [r["boxes"][-1] for r in hand]
    report: dict[str, Any] = {
        "scenario": "swarm-forage",
        "hierarchy": hierarchy,
        "seed": seed,
        "ticks": limit,
        "episodes": episodes,
        **counts,
        "learned": {"boxes": boxes_l, "weight": [r["weight"][-1] for r in learned],
                    "delivered": [r["delivered"] for r in learned]},
        "hand_coded": {"boxes": boxes_h, "weight": [r["weight"][-1] for r in hand],
                       "delivered": [r["delivered"] for r in hand]},
        "boxes_ratio": (float(np.sum(boxes_l)) / float(np.sum(boxes_h))) if np.sum(boxes_h) else None,
        "curves": {"ticks": learned[0]["ticks"], "learned": [r["boxes"] for r in learned],
                   "hand_coded": [r["boxes"] for r in hand],
                   "learned_weight": [r["weight"] for r in learned],
                   "hand_coded_weight": [r["weight"] for r in hand]},
        "running_seconds": round(time.perf_counter() - t0, 1),
    }
    if plot is not None:
        report["plot"] = str(plot_swarm(report, plot))
    if gif is not None:
        report["gif"] = str(render_swarm_gif(sc, session.library, 1_000_000 + seed * 1000, gif, ticks=limit,
                                             every=gif_every))
    session.close()
    return report


def plot_swarm(report: dict[str, Any], path: str | Path) -> Path:
    """Boxes and weight collected over time, learned against hand-coded (mean over fields, each field faint)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    c = report["curves"]
    t = np.asarray(c["ticks"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, label in ((axes[0], "", "boxes collected"), (axes[1], "_weight", "weight collected (foragers needed)")):
        for name, colour, title in (("learned", "tab:blue", "learned (HiTAB)"), ("hand_coded", "tab:orange",
                                                                                   "hand-coded")):
            runs = np.asarray(c[name + key], dtype=float)
            for r in runs:
                ax.plot(t, r, color=colour, alpha=0.25, lw=0.8)
            ax.plot(t, runs.mean(axis=0), color=colour, lw=2, label=title)
        ax.set_xlabel("tick")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"swarm-forage {report['hierarchy']}: {report['episodes']} field(s), seed {report['seed']}")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def render_swarm_gif(sc: Any, library: Any, seed: int, path: str | Path, *, ticks: int, every: int = 10,
                     size: int = 500, fps: float = 15.0) -> Path:
    """An animated GIF of the learned swarm on the field of ``seed``: foragers (attached ones red), boxes, home."""
    from PIL import Image, ImageDraw

    from hitab.scenarios.swarm_forage import top_behaviour

    world = sc.make_world(seed)
    team = sc.team(Runtime(library, world, behaviour="idle", seed=seed))
    top = team.levels - 1
    team.assign(top, np.arange(team.size(top)), top_behaviour(sc.config.levels))
    s = size / world.size
    frames = []
    for t in range(ticks + 1):
        if t % every == 0:
            im = Image.new("RGB", (size, size), (250, 250, 246))
            d = ImageDraw.Draw(im)
            hx, hy, hr = world.home[0] * s, size - world.home[1] * s, world.home_radius * s
            d.ellipse([hx - hr, hy - hr, hx + hr, hy + hr], outline=(40, 120, 40), width=2)
            for bx, by, r, need, n in zip(world.bx, world.by, world.radius, world.need, world.n_attached, strict=True):
                x, y, rr = bx * s, size - by * s, max(2.0, r * s)
                fill = (150, 110, 60) if n >= need else (200, 170, 120)
                d.ellipse([x - rr, y - rr, x + rr, y + rr], fill=fill)
            free = world.attached < 0
            dot = 1.0 if world.n_agents > 1000 else 1.5
            for mask, colour in ((free, (30, 60, 160)), (~free, (200, 30, 30))):
                for x, y in zip(world.x[mask] * s, size - world.y[mask] * s, strict=True):
                    d.rectangle([x - dot, y - dot, x + dot, y + dot], fill=colour)
            d.text((6, 6), f"tick {t}  boxes {world.collected}  weight {world.weight}", fill=(0, 0, 0))
            frames.append(im)
        if t < ticks:
            team.step()
    out = Path(path)
    frames[0].save(out, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    return out


def format_swarm_report(r: dict[str, Any]) -> str:
    lines = [f"swarm-forage {r['hierarchy']} (seed {r['seed']}): taught in {r['examples']} examples"
             f" ({'every HFA learned' if r['all_learned'] else 'NOT every HFA passed its clean rounds'})"]
    for name, h in r["per_hfa"].items():
        lines.append(f"  {name:<16} {h['examples']:>4} examples ({h['demonstrations']} + {h['corrections']} "
                     f"corrections), {h['rounds']} rounds")
    lines.append("  per level: " + ", ".join(f"{k}: {v}" for k, v in r["examples_per_level"].items()))
    lines.append(f"  {r['episodes']} fresh field(s), {r['ticks']} ticks each:")
    lines.append(f"    learned swarm:    boxes {r['learned']['boxes']}, weight {r['learned']['weight']}")
    lines.append(f"    hand-coded swarm: boxes {r['hand_coded']['boxes']}, weight {r['hand_coded']['weight']}")
    if r["boxes_ratio"] is not None:
        lines.append(f"    learned / hand-coded boxes: {r['boxes_ratio']:.2f} (goal: at least 0.90)")
    for key in ("plot", "gif"):
        if key in r:
            lines.append(f"  {key}: {r[key]}")
    lines.append(f"  time: {r['teaching_seconds']:.0f} s teaching, {r['running_seconds']:.0f} s running")
    return "\n".join(lines)
