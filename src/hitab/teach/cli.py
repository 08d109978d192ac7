"""``hitab examples``, ``learn``, ``export`` and ``import``: projects from the command line."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hitab.argtypes import names_of, positive_int
from hitab.errors import HitabError, StoreError
from hitab.model.examples import ExampleStatus
from hitab.model.fileio import is_sqlite, write_atomically, write_text_atomically
from hitab.model.jsonfmt import (
    check_library,
    hfa_to_json,
    library_from_json,
    library_to_json,
    read_json,
)
from hitab.model.library import Library, basics
from hitab.store.inuse import Claim, Holder, claim
from hitab.store.project import Project
from hitab.teach.session import load_project_library, relearn

__all__ = ["add_commands", "is_project", "project_library"]

def is_project(path: str | Path) -> bool:
    """Whether ``path`` is a SQLite file (a hitab project) rather than a library JSON file."""
    return is_sqlite(path)


def project_library(project: Project) -> Library:
    """The library a project holds, on the basics it names."""
    name = project.meta("basics")
    if name is None:
        raise StoreError("the project names no basic behaviours (meta 'basics'); it holds no library yet",
                         file=str(project.path))
    return load_project_library(project, basics(name))


def _open(path: str, *, readonly: bool) -> Project:
    if not Path(path).exists():
        raise StoreError("does not exist; give the path of a hitab project file (.hitab)", file=path)
    return Project.open(path, create=False, readonly=readonly)


# How long a command that changes a project waits for another such command (not a trainer) to finish.
CLAIM_WAIT = 60.0


def _claim(path: str, command: str) -> Claim:
    """Hold ``path`` for this command: refused at once while a trainer has it, waits for a short command."""

    def waiting(who: Holder) -> None:
        print(f"hitab: {path} is in use by {who.describe()}; waiting up to {CLAIM_WAIT:.0f} s for it to finish",
              file=sys.stderr)

    return claim(path, command, wait=CLAIM_WAIT, waiting=waiting)


def _scenario_names() -> list[str]:
    from hitab.world.scenarios import scenario_names

    return scenario_names()


def _scenario_arg(text: str) -> str:
    """A scenario's name, or an environment's (gymnasium:ID, pettingzoo:MODULE: checked when it is made)."""
    if ":" in text and text.partition(":")[0] in ("gymnasium", "pettingzoo"):
        return text
    return names_of("scenario", _scenario_names)(text)


def cmd_examples(args: argparse.Namespace) -> int:
    with _open(args.project, readonly=True) as p:
        statuses = None if args.all else (ExampleStatus.ACTIVE,)
        rows = p.examples(args.hfa, statuses=statuses)
        if args.format == "jsonl":
            for e in rows:
                print(json.dumps(_row(e), allow_nan=False))
            return 0
        names = sorted({k for e in rows for k in e.features})
        head = ["id", "hfa", "from", "to", "kind", "status", "agent", "tick", "episode", *names]
        table = [[e.id, e.hfa, e.from_state, e.to_state, e.kind.value, e.status.value, e.agent, e.tick, e.episode,
                  *(_num(e.features.get(n)) for n in names)] for e in rows]
        if args.format == "csv":
            out = io.StringIO()
            w = csv.writer(out, lineterminator="\n")
            w.writerow(head)
            w.writerows(table)
            sys.stdout.write(out.getvalue())
            return 0
        widths = [max(len(str(x)) for x in col) for col in zip(head, *table, strict=True)] if rows else [len(h) for h in head]
        print("  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)))
        for r in table:
            print("  ".join(str(x).ljust(w) for x, w in zip(r, widths, strict=True)))
        print(f"{len(rows)} example{'s' if len(rows) != 1 else ''}", file=sys.stderr)
    return 0


def _num(v: float | None) -> str:
    if v is None:
        return ""
    return "nan" if math.isnan(v) else f"{v:g}"


def _row(e: Any) -> dict[str, Any]:
    return {
        "id": e.id, "hfa": e.hfa, "from": e.from_state, "to": e.to_state, "kind": e.kind.value,
        "status": e.status.value, "agent": e.agent, "tick": e.tick, "episode": e.episode, "pair": e.pair,
        "created": e.created, "features": {k: (None if math.isnan(v) else v) for k, v in e.features.items()},
    }


def cmd_learn(args: argparse.Namespace) -> int:
    if not Path(args.project).exists():
        raise StoreError("does not exist; give the path of a hitab project file (.hitab)", file=args.project)
    with _claim(args.project, "hitab learn"), _open(args.project, readonly=False) as p:
        lib = project_library(p)
        names = [args.hfa] if args.hfa else lib.order()
        for n in names:
            lib.hfa(n)
            clf = args.classifier or p.meta(f"classifier:{n}") or "c45"
            if args.classifier:
                p.set_meta(f"classifier:{n}", args.classifier)
            r = relearn(p, lib, n, classifier=clf, force=args.force)
            print(f"{r.summary()} ({clf}; {len(r.unchanged)} unchanged, {len(r.staying)} staying, "
                  f"{r.examples} examples read)")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    if args.python:
        return _export_python(args)
    if args.bind or args.output:
        raise HitabError("--bind and -o go with --python: hitab export --python PROJECT BEHAVIOUR [-o OUT.py]")
    out = Path(args.out)
    if out.exists() and (is_project(out) or out.resolve() == Path(args.project).resolve()):
        raise HitabError(f"{args.out} is a hitab project, not a JSON file to write: choose another OUT.json "
                         "(nothing was written)")
    if not out.parent.is_dir():
        raise HitabError(f"{args.out}: the folder {str(out.parent)!r} does not exist (nothing was written)")
    with _open(args.project, readonly=True) as p:
        lib = project_library(p)
        doc = library_to_json(lib)
    try:
        write_text_atomically(out, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    except OSError as e:
        raise HitabError(f"{args.out}: could not be written ({e.strerror or e}); nothing was written") from None
    print(f"wrote {len(doc['behaviours'])} HFAs to {args.out}")
    return 0


def _export_python(args: argparse.Namespace) -> int:
    """``hitab export --python PROJECT BEHAVIOUR``: one NumPy-only module running the learned HFA."""
    from hitab.adapters.standalone import export_python

    bad = [kv for kv in args.bind if "=" not in kv]
    if bad:
        raise HitabError(f"--bind takes PARAM=TARGET, such as T=home. Got {bad[0]!r}.")
    with _open(args.project, readonly=True) as p:
        lib = project_library(p)
    text = export_python(lib, args.out, dict(kv.split("=", 1) for kv in args.bind), source=Path(args.project).name)
    out = Path(args.output or f"{args.out}.py")
    if out.exists() and is_project(out):
        raise HitabError(f"{out} is a hitab project, not a Python file to write: choose another -o (nothing was written)")
    if not out.parent.is_dir():
        raise HitabError(f"{out}: the folder {str(out.parent)!r} does not exist (nothing was written)")
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(out)
    except OSError as e:
        raise HitabError(f"{out}: could not be written ({e.strerror or e}); nothing was written") from None
    finally:
        tmp.unlink(missing_ok=True)
    print(f"wrote {out}: {args.out} as plain Python (NumPy only), {text.count(chr(10))} lines")
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    doc = read_json(args.library)
    problems = check_library(doc, file=args.library)
    if len(problems) == 1:
        raise HitabError(f"{problems[0]}; nothing was imported")
    if problems:
        for e in problems:
            print(e, file=sys.stderr)
        raise HitabError(f"{args.library}: {len(problems)} problems (listed above); nothing was imported")
    if not Path(args.project).exists():
        library_from_json(doc, file=args.library)  # a new project is made only for a library that loads
    with _claim(args.project, "hitab import"), (
            _open(args.project, readonly=False) if Path(args.project).exists() else Project.open(args.project)) as p:
        name = p.meta("basics")
        file_basics = doc.get("basics")
        if name is not None and file_basics is not None and name != file_basics:
            raise HitabError(f"{args.library} is built on basics {file_basics!r}, the project on {name!r}")
        base = project_library(p) if name is not None else None
        lib = library_from_json(doc, base=base, file=args.library)  # validated against the project's HFAs too
        if name is None and file_basics is not None:
            p.set_meta("basics", file_basics)
        for n in lib.order():
            if n in doc["behaviours"]:
                p.put_definition(n, hfa_to_json(lib.hfa(n)))
        print(f"imported {len(doc['behaviours'])} HFAs into {args.project}")
    return 0


def _claim_demo_project(project: str | None) -> Claim | None:
    """A demo teaching into an existing project holds it (a new one is made by the demo itself)."""
    return _claim(project, "hitab demo") if project and Path(project).exists() else None


def _print_report(args: argparse.Namespace, report: dict[str, Any], text: Callable[[dict[str, Any]], str]) -> int:
    print(json.dumps(report, indent=2) if args.json else text(report))
    return 0


def cmd_swarm_demo(args: argparse.Namespace) -> int:
    from hitab.teach.swarm_demo import format_swarm_report, run_swarm_demo

    if args.monolithic or args.curriculum != "basic":
        raise HitabError("swarm-forage has one curriculum and no flat form; it is compared with the hand-coded swarm")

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
        report = run_demo(
            args.scenario, seed=args.seed, monolithic=args.monolithic, episodes=args.episodes or 100,
            project=args.project, progress=progress, curriculum=args.curriculum,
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
    from hitab.world.scenarios import scenario as get_scenario
    from hitab.world.scenarios.base import run_episodes

    sc = get_scenario(args.scenario)
    with _open(args.project, readonly=True) as p:
        lib = project_library(p)
    lib.hfa(args.behaviour)
    bad = [kv for kv in args.bind if "=" not in kv]
    if bad:
        raise HitabError(f"--bind takes PARAM=TARGET, such as T=home. Got {bad[0]!r}.")
    bindings = dict(kv.split("=", 1) for kv in args.bind)
    # The episodes run side by side as copies of one world per hundred, vectorised.
    bar = tqdm(total=args.episodes, desc=f"running {args.behaviour}", unit=" episode",
               disable=args.episodes < 5 or args.quiet)
    done = [0]

    def progress(k: int) -> None:
        bar.update(k - done[0])
        done[0] = k

    # A team scenario's whole task is its top coordinator HFA over the whole team: the scenario runs it.
    team_task = getattr(sc, "evaluate_library", None) is not None and args.behaviour == sc.task.name
    if team_task and (bindings or args.ticks is not None or args.render is not None):
        raise HitabError(
            f"{args.behaviour!r} is the coordinator of the {args.scenario} team: it runs with the scenario's own "
            "team and time limit, without --bind, --ticks or --render"
        )
    try:
        if team_task:
            ev = sc.evaluate_library(lib, episodes=args.episodes, first_seed=args.seed)  # type: ignore[attr-defined]
            progress(args.episodes)
        else:
            ev = run_episodes(sc, lib, args.behaviour, bindings=bindings, episodes=args.episodes,
                              first_seed=args.seed, ticks=args.ticks, progress=progress)
    finally:
        bar.close()
    if args.episodes < 5:
        for i, (seed, c, ok, t) in enumerate(zip(ev.seeds, ev.copies, ev.successes, ev.ticks, strict=True)):
            print(f"episode {i} (seed {seed}, copy {c}): {'success' if ok else 'failure'} after {t} ticks")
    print(f"{args.behaviour} on {args.scenario}: {sum(ev.successes)}/{args.episodes} episodes succeeded")
    if args.render is not None and hasattr(sc, "render_world"):
        _render_env_episode(sc, lib, args, bindings)
    elif args.render is not None:
        from hitab.world.render import render_gif, render_png, snapshot

        # One more episode, alone in its world, recorded frame by frame.
        world = sc.make_world(args.seed)
        rt = Runtime(lib, world, behaviour=args.behaviour, bindings=bindings, seed=args.seed)
        frames = [snapshot(world, rt)]  # type: ignore[arg-type]
        for t in range(args.ticks or sc.max_ticks):
            rt.step()
            if (t + 1) % args.every == 0:
                frames.append(snapshot(world, rt))  # type: ignore[arg-type]
            if sc.step_done(world):
                frames.append(snapshot(world, rt))  # type: ignore[arg-type]
                break
        ok = all(sc.success(world, rt, a) for a in range(world.n_agents))
        gif = render_gif(frames, args.render)
        png = render_png(frames[-1], Path(args.render).with_suffix(".png"))
        print(f"wrote {gif} ({len(frames)} frames of the episode of seed {args.seed}, alone in its world: "
              f"{'success' if ok else 'failure'} after {world.tick} ticks) and {png}")
    return 0


def _render_env_episode(sc: Any, lib: Library, args: argparse.Namespace, bindings: dict[str, str]) -> None:
    """One more episode of an environment's scenario, drawn by the environment itself (its rgb_array frames)."""
    from PIL import Image

    from hitab.model.runtime import Runtime

    world = sc.render_world(args.seed)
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
    e = sub.add_parser("examples", help="list a project's examples")
    e.add_argument("project")
    e.add_argument("--hfa", help="only this HFA's examples")
    e.add_argument("--format", choices=["table", "csv", "jsonl"], default="table")
    e.add_argument("--all", action="store_true", help="include undone and deleted examples")
    e.set_defaults(fn=cmd_examples)

    learn = sub.add_parser("learn", help="relearn the transition functions whose examples changed")
    learn.add_argument("project")
    learn.add_argument("--hfa", help="only this HFA (default: every HFA, bottom-up)")
    learn.add_argument("--classifier", help="c45 (default), svm, knn, cart, forest, …")
    learn.add_argument("--force", action="store_true", help="relearn every state, changed or not")
    learn.set_defaults(fn=cmd_learn)

    x = sub.add_parser("export", help="write a project's library as JSON, or one behaviour as plain Python",
                       description="hitab export PROJECT OUT.json: the library as JSON. "
                       "hitab export --python PROJECT BEHAVIOUR [-o OUT.py] [--bind P=TARGET]: one module, "
                       "NumPy only, that runs the learned HFA with its trees as plain code.")
    x.add_argument("project")
    x.add_argument("out", metavar="OUT.json|BEHAVIOUR")
    x.add_argument("--python", action="store_true", help="write BEHAVIOUR as a standalone Python module")
    x.add_argument("-o", "--output", help="with --python: the module's file (default: BEHAVIOUR.py)")
    x.add_argument("--bind", action="append", default=[], metavar="PARAM=TARGET",
                   help="with --python: a target for one of the behaviour's parameters")
    x.set_defaults(fn=cmd_export)

    i = sub.add_parser("import", help="add a library JSON file's HFAs to a project")
    i.add_argument("project")
    i.add_argument("library", metavar="IN.json")
    i.set_defaults(fn=cmd_import)

    d = sub.add_parser("demo", help="teach a scenario with its scripted demonstrator, then evaluate it")
    d.add_argument("scenario", nargs="?", default="servo", type=_scenario_arg,
                   help="servo (default), patrol, …")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--monolithic", action="store_true", help="teach the task as one flat HFA instead")
    d.add_argument("--curriculum", default="basic", choices=["basic", "atomic"],
                   help="basic (default: from hand-written behaviours such as goto) or atomic (from forward, "
                        "turn_left, turn_right, stop, load/unload: goto and the rest are taught)")
    d.add_argument("--episodes", type=positive_int, help="fresh evaluation episodes (default 100; swarm-forage: 1 field)")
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

    r = sub.add_parser("run", help="run a saved behaviour in a scenario's worlds")
    r.add_argument("project")
    r.add_argument("behaviour")
    r.add_argument("--scenario", required=True, type=_scenario_arg)
    r.add_argument("--episodes", type=positive_int, default=1)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--ticks", type=positive_int, help="ticks per episode (default: the scenario's time limit)")
    r.add_argument("--bind", action="append", default=[], metavar="PARAM=TARGET", help="bind a parameter")
    r.add_argument("--render", metavar="OUT.gif", help="also run the episode of --seed alone and write it as an "
                   "animated GIF and its last frame as a PNG")
    r.add_argument("--every", type=positive_int, default=2, help="record every Nth tick (default 2)")
    r.add_argument("--quiet", action="store_true")
    r.set_defaults(fn=cmd_run)
