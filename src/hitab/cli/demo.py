"""``hitab demo`` and ``hitab run``: teach a scenario with its scripted demonstrator; run a saved behaviour."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hitab.cli._project import (
    claim_project,
    known_bindings,
    open_project,
    parse_bindings,
    scenario_arg,
)
from hitab.cli.argtypes import positive_int
from hitab.errors import HitabError

if TYPE_CHECKING:
    from hitab.model.library import Library
    from hitab.scenarios.base import Scenario
    from hitab.store.inuse import Claim

__all__ = ["add_commands"]


def _claim_demo_project(project: str | None) -> Claim | None:
    """A demo teaching into an existing project holds it (a new one is made by the demo itself)."""
    return claim_project(project, "hitab demo") if project and Path(project).exists() else None


def _print_report(args: argparse.Namespace, report: dict[str, Any], text: Callable[[dict[str, Any]], str]) -> int:
    print(json.dumps(report, indent=2) if args.json else text(report))
    return 0


def cmd_swarm_demo(args: argparse.Namespace) -> int:
    from hitab.teach.swarm_demo import format_swarm_report, run_swarm_demo

    if args.monolithic or args.curriculum != "basic":
        raise HitabError("swarm-forage has one curriculum and no flat form; it is compared with the hand-coded swarm")
    if args.errors != "none" or args.total_budget is not None:
        raise HitabError("--errors and --total-budget apply to the other scenarios; swarm-forage is taught without them")

    def progress(msg: str) -> None:
        if not (args.json or args.quiet):
            print(f"  {msg}", file=sys.stderr, flush=True)

    held = _claim_demo_project(args.project)
    try:
        report = run_swarm_demo(
            args.hierarchy or "L4", seed=args.seed, episodes=args.episodes or 1, ticks=args.ticks,
            project=args.project, plot=args.plot, gif=args.gif, progress=progress,
        )
    finally:
        if held is not None:
            held.release()
    return _print_report(args, report, format_swarm_report)


def cmd_demo(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from hitab.teach.demo import format_report, run_demo

    if args.scenario == "swarm-forage":
        return cmd_swarm_demo(args)
    for flag in ("hierarchy", "plot", "gif", "ticks"):
        if getattr(args, flag) is not None:
            raise HitabError(f"--{flag} applies to swarm-forage only; {args.scenario!r} does not take it")
    held = _claim_demo_project(args.project)
    bar = None if args.json or args.quiet else tqdm(desc=f"teaching {args.scenario}", unit=" round", leave=False)

    def progress(msg: str) -> None:
        if bar is not None:
            bar.set_postfix_str(msg, refresh=False)
            bar.update(1)

    try:
        from hitab.teach.demonstrator import ErrorModel

        report = run_demo(
            args.scenario, seed=args.seed, monolithic=args.monolithic, episodes=args.episodes or 100,
            project=args.project, progress=progress, curriculum=args.curriculum,
            errors=ErrorModel.named(args.errors), total_budget=args.total_budget,
        )
    finally:
        if bar is not None:
            bar.close()
        if held is not None:
            held.release()
    return _print_report(args, report, format_report)


def cmd_run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from hitab.model.runtime import Runtime
    from hitab.scenarios.base import run_episodes
    from hitab.teach.projectlib import (
        ScenarioRecord,
        check_library_fits,
        project_library,
        project_scenario,
    )

    with open_project(args.project, readonly=True) as p:
        record = project_scenario(p)
        if args.scenario is not None and (record is None or record.name != args.scenario):
            # Another scenario than the project's own runs with its defaults; the project's own with its options.
            record = ScenarioRecord(args.scenario)
        elif record is None:
            raise HitabError(f"{args.project}: does not say which scenario it was made for (a project made by "
                             "hitab import); give --scenario NAME")
        sc = record.make()
        check_library_fits(p, sc)
        lib = project_library(p)
    if args.behaviour is None:
        args.behaviour = sc.task.name
    bindings = known_bindings(lib, args.behaviour, parse_bindings(args.bind), args.project)
    name = record.name
    # A team scenario's whole task is its top coordinator HFA over the whole team: the scenario runs it.
    team_task = sc.task.level > 0 and args.behaviour == sc.task.name
    if team_task and (bindings or args.ticks is not None or args.render is not None):
        raise HitabError(
            f"{args.behaviour!r} is the coordinator of the {name} team: it runs with the scenario's own "
            "team and time limit, without --bind, --ticks or --render"
        )
    if args.behaviour == sc.task.name and not team_task:  # the task runs bound as it was taught (--bind overrides)
        bindings = {**dict(sc.task.bindings), **bindings}
    # The episodes run side by side as copies of one world per hundred, vectorised; each one's end is said.
    bar = tqdm(total=args.episodes, desc=f"running {args.behaviour}", unit=" episode",
               disable=args.episodes < 5 or args.quiet)
    done = [0]

    def progress(k: int) -> None:
        bar.update(k - done[0])
        done[0] = k

    try:
        if team_task:
            ev = sc.evaluate_library(lib, episodes=args.episodes, first_seed=args.seed)
            progress(args.episodes)
        else:
            ev = run_episodes(sc, lib, args.behaviour, bindings=bindings, episodes=args.episodes,
                              first_seed=args.seed, ticks=args.ticks, progress=progress)
    finally:
        bar.close()
    if not args.quiet:
        for line in episode_lines(ev):
            print(line)
    print(f"{args.behaviour} on {name}: {sum(ev.successes)}/{args.episodes} episodes succeeded "
          f"({ev.rate:.0%}; success as the scenario judges it)")
    if args.render is not None and sc.draws_itself:
        _render_env_episode(sc, lib, args, bindings)
    elif args.render is not None:
        from hitab.world.render import render_gif, render_png, snapshot

        # One more episode, alone in its world, recorded frame by frame.
        world = sc.make_world(args.seed)
        rt = Runtime(lib, world, behaviour=args.behaviour, bindings=bindings, seed=args.seed)
        frames = [snapshot(world, rt)]
        for t in range(args.ticks or sc.max_ticks):
            rt.step()
            if (t + 1) % args.every == 0:
                frames.append(snapshot(world, rt))
            if sc.step_done(world):
                frames.append(snapshot(world, rt))
                break
        ok = all(sc.success(world, rt, a) for a in range(world.n_agents))
        gif = render_gif(frames, args.render)
        png = render_png(frames[-1], Path(args.render).with_suffix(".png"))
        print(f"wrote {gif} ({len(frames)} frames of the episode of seed {args.seed}, alone in its world: "
              f"{'success' if ok else 'failure'} after {world.tick} ticks{_alone_note(ev)}) and {png}")
    return 0


def episode_lines(ev: Any) -> list[str]:
    """One line per episode as it ended: success or failure, its length, and the count and rate so far."""
    n = len(ev.successes)
    per_world = {s: sum(1 for x in ev.seeds if x == s) for s in set(ev.seeds)}
    lines, ok = [], 0
    for i, (seed, c, good, t) in enumerate(zip(ev.seeds, ev.copies or (0,) * n, ev.successes, ev.ticks, strict=True)):
        ok += bool(good)
        where = f"seed {seed}" + (f", copy {c} of {per_world[seed]} side by side" if per_world[seed] > 1 else "")
        lines.append(f"episode {i + 1}/{n} ({where}): {'success' if good else 'failure'} after {t} ticks; "
                     f"{ok}/{i + 1} so far ({ok / (i + 1):.0%})")
    return lines


def _alone_note(ev: Any) -> str:
    """Why the rendered episode may differ from the first one judged: copies of one world start elsewhere."""
    if len(ev.seeds) > 1 and ev.seeds.count(ev.seeds[0]) > 1:
        return (f"; it is not episode 1 above, which ran as copy 0 of {ev.seeds.count(ev.seeds[0])} side by side "
                "in one world and so started elsewhere")
    return ""


def _render_env_episode(sc: Scenario, lib: Library, args: argparse.Namespace, bindings: dict[str, str]) -> None:
    """One more episode of an environment's scenario, drawn by the environment itself (its rgb_array frames)."""
    from PIL import Image

    from hitab.model.fileio import write_atomically
    from hitab.model.runtime import Runtime

    world: Any = sc.render_world(args.seed)  # it draws itself: world.frame() is its picture
    rt = Runtime(lib, world, behaviour=args.behaviour, bindings=bindings, seed=args.seed)
    frames = [Image.fromarray(world.frame())]
    for t in range(args.ticks or sc.max_ticks):
        rt.step()
        over = sc.step_done(world)
        if (t + 1) % args.every == 0 or over:
            frames.append(Image.fromarray(world.frame()))
        if over:
            break
    ok = all(sc.success(world, rt, a) for a in range(world.n_agents))
    out = Path(args.render)
    write_atomically(out, lambda f: frames[0].save(f, format="GIF", save_all=True, append_images=frames[1:],
                                                  duration=100, loop=0), binary=True)
    png = out.with_suffix(".png")
    frames[-1].save(png)
    print(f"wrote {out} ({len(frames)} frames of the episode of seed {args.seed}, drawn by the environment: "
          f"{'success' if ok else 'failure'} after {world.tick} ticks) and {png}")


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    d = sub.add_parser("demo", help="teach a scenario with its scripted demonstrator, then evaluate it",
                       description="Teach a scenario's curriculum bottom-up with its scripted demonstrator, exactly "
                       "as a person would at the trainer (demonstrate, test, correct), then run the result on fresh "
                       "episodes and report. --project keeps the project, which remembers its scenario.")
    d.add_argument("scenario", nargs="?", default="servo", type=scenario_arg,
                   help="servo (default), patrol, …")
    d.add_argument("--seed", type=int, default=0, help="seed of the teaching and of the first episode (default 0)")
    d.add_argument("--monolithic", action="store_true", help="teach the task as one flat HFA instead")
    d.add_argument("--curriculum", default="basic", choices=["basic", "atomic"],
                   help="basic (default: from hand-written behaviours such as goto) or atomic (from forward, "
                        "turn_left, turn_right, stop, load/unload: goto and the rest are taught)")
    d.add_argument("--episodes", type=positive_int, help="fresh evaluation episodes (default 100; swarm-forage: 1 field)")
    d.add_argument("--errors", choices=["none", "novice"], default="none",
                   help="how the scripted demonstrator errs: never (default) or as a new user (late presses, "
                        "wrong keys, missed mistakes)")
    d.add_argument("--total-budget", type=positive_int, metavar="B",
                   help="examples over all lessons together, shared between lessons (default: none)")
    d.add_argument("--hierarchy", choices=["L1", "L2", "L3", "L4"],
                   help="swarm-forage: the published configuration (default L4: 3,125 foragers, 4 levels)")
    d.add_argument("--ticks", type=positive_int, help="swarm-forage: ticks per field (default: the hierarchy's)")
    d.add_argument("--plot", metavar="OUT.png", help="swarm-forage: plot boxes and weight over time against "
                                                     "the hand-coded swarm")
    d.add_argument("--gif", metavar="OUT.gif", help="swarm-forage: animate the learned swarm on the first field")
    d.add_argument("--project", help="keep the project file here (default: a temporary file)")
    d.add_argument("--json", action="store_true", help="print the report as JSON")
    d.add_argument("--quiet", action="store_true", help="no progress bar")
    d.set_defaults(fn=cmd_demo)

    r = sub.add_parser(
        "run", help="run a saved behaviour in a scenario's worlds",
        description="Run a behaviour of a project on fresh episodes of a scenario and say how each ended (the "
        "scenario's own success); --render also writes one episode as an animated GIF. Without BEHAVIOUR it runs "
        "the scenario's whole task; without --scenario, the scenario the project was made in (hitab demo and "
        "hitab serve remember it).")
    r.add_argument("project", help="the project file (.hitab)")
    r.add_argument("behaviour", nargs="?", help="the HFA to run (default: the scenario's task, its last lesson)")
    r.add_argument("--scenario", type=scenario_arg,
                   help="the scenario whose worlds it runs in (default: the project's own)")
    r.add_argument("--episodes", type=positive_int, default=1, help="fresh episodes to run (default 1)")
    r.add_argument("--seed", type=int, default=0, help="seed of the first episode's world (default 0)")
    r.add_argument("--ticks", type=positive_int, help="ticks per episode (default: the scenario's time limit)")
    r.add_argument("--bind", action="append", default=[], metavar="PARAM=TARGET", help="bind a parameter")
    r.add_argument("--render", metavar="OUT.gif", help="also run the episode of --seed alone and write it as an "
                   "animated GIF and its last frame as a PNG")
    r.add_argument("--every", type=positive_int, default=2, help="record every Nth tick (default 2)")
    r.add_argument("--quiet", action="store_true", help="no progress bar and no line per episode")
    r.set_defaults(fn=cmd_run)
