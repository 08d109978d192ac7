"""``hitab experiment list | run NAME | report DIR``: the experiments from the command line."""

from __future__ import annotations

import argparse
import shlex
import sys
import textwrap

from hitab.errors import ExperimentError

# The backends' names are spelled here so that building the parser imports no experiment.
BACKENDS = ("serial", "process", "ray")

__all__ = ["BACKENDS", "add_commands"]


def cmd_list(args: argparse.Namespace) -> int:
    from hitab.experiments.registry import get, names

    for name in names():
        exp = get(name)
        print(name)
        print(textwrap.fill(exp.description, width=96, initial_indent="    ", subsequent_indent="    "))
    return 0


def _whole(text: str, what: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise ExperimentError(f"{what} must be a whole number >= 1. Got {text!r} instead.") from None
    if n < 1:
        raise ExperimentError(f"{what} must be a whole number >= 1. Got {n} instead.")
    return n


def cmd_run(args: argparse.Namespace) -> int:
    from hitab.experiments.registry import Options, get
    from hitab.experiments.runner import run_experiment

    exp = get(args.name)
    seeds = None if args.seeds is None else _whole(args.seeds, "--seeds")
    workers = None if args.workers is None else _whole(args.workers, "--workers")
    backend = args.backend or ("ray" if args.address else "process" if workers and workers > 1 else "serial")
    command = shlex.join(getattr(args, "command_line", None) or ["hitab", *sys.argv[1:]])
    outcome = run_experiment(exp, Options(quick=args.quick, seeds=seeds, novice=args.novice), out=args.out,
                             backend=backend, workers=workers, address=args.address, progress=not args.quiet,
                             command=command)
    resumed = f", {outcome.skipped} already in {outcome.out / 'results.jsonl'}" if outcome.skipped else ""
    print(f"{exp.name}: {outcome.grid} runs ({outcome.ran} run now on {backend}{resumed}) "
          f"in {outcome.seconds:.1f} s")
    print(f"report: {outcome.out / 'report.md'}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from hitab.experiments.runner import render_report

    outcome = render_report(args.dir)
    print(f"{outcome.experiment.name}: {len(outcome.records)} of {outcome.grid} runs reported")
    print(f"report: {outcome.out / 'report.md'}")
    return 0


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    e = sub.add_parser("experiment", help="run named experiments (serial, processes or Ray) and report them",
                       description="Named experiments: list them, run one's grid, or render its report again.")
    esub = e.add_subparsers(dest="experiment_command", metavar="list|run|report", required=True)

    ls = esub.add_parser("list", help="the experiments and what each measures",
                         description="List the named experiments: each one's grid and what it measures.")
    ls.set_defaults(fn=cmd_list)

    r = esub.add_parser("run", help="run an experiment's grid (resuming a folder's finished runs), then report",
                        description="Run every point of an experiment's grid, appending each result to "
                        "OUT/results.jsonl as it finishes (a rerun resumes), then write the report.")
    r.add_argument("name", help="experiment name (see `hitab experiment list`)")
    r.add_argument("--quick", action="store_true", help="a small grid, for a first look")
    r.add_argument("--seeds", metavar="N", help="seeds a point (default: the experiment's own)")
    r.add_argument("--workers", metavar="K", help="runs at once (default: the cores, for process and ray)")
    r.add_argument("--backend", choices=BACKENDS,
                   help="serial (default), process, or ray (needs pip install 'hitab[ray]')")
    r.add_argument("--address", metavar="A", help="join this running Ray cluster (implies --backend ray)")
    r.add_argument("--out", metavar="DIR", help="results folder (default: experiments/NAME)")
    r.add_argument("--novice", action="store_true", help="the demonstrator's novice error model, where it applies")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(fn=cmd_run)

    rep = esub.add_parser("report", help="render report.md, plots and summary.json again from DIR/results.jsonl",
                          description="Write an experiment folder's report.md, plots and summary.json again from "
                          "its results.jsonl, without running anything.")
    rep.add_argument("dir", metavar="DIR", help="the folder an experiment run wrote (its --out)")
    rep.set_defaults(fn=cmd_report)
