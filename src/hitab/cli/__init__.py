"""The ``hitab`` command: thin faces over the library, the store, teaching, the web trainer and experiments.

One module per group of sub-commands; each adds its sub-commands to the
parser and imports what a command needs only when that command runs, so
``hitab --help`` answers at once:

- ``library``: ``show``, ``check`` (library files and projects, read only)
- ``project``: ``examples``, ``learn``, ``export``, ``import`` (a project's examples and library)
- ``demo``: ``demo``, ``run`` (teaching a scenario by its demonstrator; running a saved behaviour)
- ``unlearn``: ``why``, ``unlearn`` (the examples behind a decision, and unlearning)
- ``serve``: ``serve`` (the web trainer; also ``python -m hitab.web``)
- ``experiment``: ``experiment list | run | report``

Every command ends through ``hitab.cli._exit.run_command``: 0 when it worked,
one line on stderr and 1 when it failed, 2 for a usage error, 130 after Ctrl+C.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from hitab.cli import demo, experiment, library, project, serve, unlearn
from hitab.cli._exit import run_command
from hitab.cli.library import example_path

__all__ = ["build_parser", "example_path", "main"]

# The order of the sub-commands in ``hitab --help``.
_FACES = (library, project, demo, unlearn, serve, experiment)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hitab",
        description="Train agent behaviours by demonstration: hierarchical finite-state automata, "
        "learned one state at a time from a demonstrator's examples.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for face in _FACES:
        face.add_commands(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``hitab`` command: 0 when it worked, 1 when it failed, 2 for a usage error.

    A failure is one line on stderr, ``hitab: error: FILE: what is wrong; what to do``.
    """
    parser = build_parser()
    args = parser.parse_args(argv)  # usage errors: argparse prints usage and exits with 2
    args.command_line = ["hitab", *(sys.argv[1:] if argv is None else argv)]  # recorded by experiments
    if not getattr(args, "fn", None):
        parser.error("give a command, such as `hitab serve`; `hitab --help` lists them all")
    return run_command(args.fn, args)
