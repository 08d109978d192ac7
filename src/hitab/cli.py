"""The ``hitab`` command: a thin face over the library, the store and the teaching session."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path

from hitab._exit import run_command
from hitab.errors import HitabError
from hitab.model.jsonfmt import check_library, library_to_json, load_library, read_json
from hitab.model.library import Library
from hitab.model.render import to_dot, to_mermaid, to_text

__all__ = ["main"]

EXAMPLE = "line.json"
PROJECT_SUFFIX = ".hitab"


def _example_path() -> Path:
    return Path(str(resources.files("hitab") / "examples" / EXAMPLE))


def _open_library(path: str | None) -> tuple[Library, str]:
    """A library from a JSON file or a project file (or the built-in example when ``path`` is None)."""
    from hitab.teach.cli import is_project, project_library

    p = Path(path) if path else _example_path()
    # A file named like a project is opened as one, so a damaged project is called that, not "not JSON".
    if is_project(p) or p.suffix == PROJECT_SUFFIX:
        from hitab.store.project import Project

        with Project.open(p, create=False, readonly=True) as project:
            return project_library(project), str(p)
    return load_library(p), str(p)


def _top(lib: Library) -> str:
    order = lib.order()
    if not order:
        raise HitabError("the library has no HFAs to show")
    used = set().union(*(lib.uses(n) for n in order))
    tops = [n for n in order if n not in used]
    return tops[-1] if tops else order[-1]


def cmd_show(args: argparse.Namespace) -> int:
    lib, where = _open_library(args.library)
    name = args.behaviour or _top(lib)
    if not lib.is_hfa(name):
        raise HitabError(f"{where}: no HFA {name!r}; it has {sorted(lib.hfas)}")
    if args.format == "json":
        doc = library_to_json(lib)
        wanted = {name} | lib.requires(name)
        doc["behaviours"] = {k: v for k, v in doc["behaviours"].items() if k in wanted}
        print(json.dumps(doc, indent=2))
    else:
        render = {"text": to_text, "dot": to_dot, "mermaid": to_mermaid}[args.format]
        sys.stdout.write(render(lib, name))
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    problems = check_library(read_json(args.library), file=args.library)
    for p in problems:
        print(p)
    if problems:
        print(f"{len(problems)} problem{'s' if len(problems) != 1 else ''} in {args.library}", file=sys.stderr)
        return 1
    lib = load_library(args.library)
    print(f"{args.library}: ok ({len(lib.hfas)} HFAs on basics {lib.basics!r})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hitab",
        description="Train agent behaviours by demonstration: hierarchical finite-state automata, "
        "learned one state at a time from a demonstrator's examples.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("show", help="show an HFA of a library as text, DOT, Mermaid or JSON")
    s.add_argument("library", nargs="?", help="library JSON file (default: the built-in example)")
    s.add_argument("behaviour", nargs="?", help="HFA to show (default: the library's top HFA)")
    s.add_argument("--format", choices=["text", "dot", "mermaid", "json"], default="text")
    s.set_defaults(fn=cmd_show)

    c = sub.add_parser("check", help="validate a library file and list its problems")
    c.add_argument("library", help="library JSON file")
    c.set_defaults(fn=cmd_check)

    for extra in _EXTRA:
        extra(sub)
    return p


def _teach_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from hitab.teach.cli import add_commands

    add_commands(sub)


def _unlearn_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from hitab.teach.unlearn_cli import add_commands

    add_commands(sub)


def _web_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from hitab.web.cli import add_commands

    add_commands(sub)


def _experiment_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    from hitab.experiments.cli import add_commands

    add_commands(sub)


# The faces over the other concerns (teaching, worlds, the web trainer) add their sub-commands here.
_EXTRA: list[Callable[[argparse._SubParsersAction[argparse.ArgumentParser]], None]] = [
    _teach_commands, _unlearn_commands, _web_commands, _experiment_commands]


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


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
