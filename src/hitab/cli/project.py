"""``hitab examples``, ``learn``, ``export`` and ``import``: a project's examples and library from the command line."""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from hitab.cli._project import (
    claim_project,
    is_project,
    known_bindings,
    known_hfa,
    open_project,
    parse_bindings,
)
from hitab.errors import HitabError, StoreError, unknown_name

if TYPE_CHECKING:
    from hitab.learn.classifiers import ClassifierChoice

__all__ = ["add_commands"]


def cmd_examples(args: argparse.Namespace) -> int:
    from hitab.model.examples import ExampleStatus

    with open_project(args.project, readonly=True) as p:
        statuses = None if args.all else (ExampleStatus.ACTIVE,)
        rows = p.examples(args.hfa, statuses=statuses)
        # Read from the stored definitions, not the library: listing examples loads no learning code.
        if args.hfa is not None and args.hfa not in (defined := p.definitions()) and not p.examples(args.hfa, statuses=None):
            raise HitabError(unknown_name("HFA", args.hfa, defined, where=args.project))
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


def _classifier_arg(text: str) -> ClassifierChoice:
    """``--classifier NAME``: a registered classifier, checked before the project is opened."""
    from hitab.errors import DefinitionError
    from hitab.learn.classifiers import ClassifierChoice

    try:
        return ClassifierChoice(text)
    except DefinitionError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def cmd_learn(args: argparse.Namespace) -> int:
    if not Path(args.project).exists():
        raise StoreError("does not exist; give the path of a hitab project file (.hitab)", file=args.project)
    from hitab.teach.projectlib import classifier_of, project_library, relearn

    chosen: ClassifierChoice | None = args.classifier
    with claim_project(args.project, "hitab learn"), open_project(args.project, readonly=False) as p:
        lib = project_library(p)
        names = [known_hfa(lib, args.hfa, args.project)] if args.hfa else lib.order()
        for n in names:
            clf = chosen or classifier_of(p, n)
            r = relearn(p, lib, n, classifier=clf, force=args.force)
            if chosen is not None:  # remembered once it has learned, so a failure does not leave it chosen
                p.set_classifier(n, chosen.name)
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
    from hitab.model.fileio import write_text_atomically
    from hitab.model.jsonfmt import library_to_json
    from hitab.teach.projectlib import project_library

    with open_project(args.project, readonly=True) as p:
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
    from hitab.teach.projectlib import project_library

    bindings = parse_bindings(args.bind)
    with open_project(args.project, readonly=True) as p:
        lib = project_library(p)
    known_bindings(lib, args.out, bindings, args.project)
    text = export_python(lib, args.out, bindings, source=Path(args.project).name)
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
    from hitab.model.jsonfmt import check_library, hfa_to_json, library_from_json, read_json
    from hitab.store.project import Project
    from hitab.teach.projectlib import project_library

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
    with claim_project(args.project, "hitab import"), (
            open_project(args.project, readonly=False) if Path(args.project).exists() else Project.open(args.project)) as p:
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


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    e = sub.add_parser("examples", help="list a project's examples",
                       description="List the examples a project holds (from-state, features, to-state and where "
                       "each came from), as a table, CSV or JSON lines. Reads only.")
    e.add_argument("project", help="the project file (.hitab)")
    e.add_argument("--hfa", help="only this HFA's examples")
    e.add_argument("--format", choices=["table", "csv", "jsonl"], default="table",
                   help="table (default), csv, or jsonl (one JSON object a line)")
    e.add_argument("--all", action="store_true", help="include undone and deleted examples")
    e.set_defaults(fn=cmd_examples)

    learn = sub.add_parser("learn", help="relearn the transition functions whose examples changed",
                           description="Relearn the transition function of every state whose examples changed since "
                           "it was last learned, bottom-up, and save them in the project. --classifier is "
                           "remembered per HFA for later runs.")
    learn.add_argument("project", help="the project file (.hitab)")
    learn.add_argument("--hfa", help="only this HFA (default: every HFA, bottom-up)")
    learn.add_argument("--classifier", type=_classifier_arg, help="c45 (default), svm, knn, cart, forest, …")
    learn.add_argument("--force", action="store_true", help="relearn every state, changed or not")
    learn.set_defaults(fn=cmd_learn)

    x = sub.add_parser("export", help="write a project's library as JSON, or one behaviour as plain Python",
                       description="hitab export PROJECT OUT.json: the library as JSON. "
                       "hitab export --python PROJECT BEHAVIOUR [-o OUT.py] [--bind P=TARGET]: one module, "
                       "NumPy only, that runs the learned HFA with its trees as plain code.")
    x.add_argument("project", help="the project file (.hitab)")
    x.add_argument("out", metavar="OUT.json|BEHAVIOUR",
                   help="the JSON file to write, or with --python the HFA to write as Python")
    x.add_argument("--python", action="store_true", help="write BEHAVIOUR as a standalone Python module")
    x.add_argument("-o", "--output", help="with --python: the module's file (default: BEHAVIOUR.py)")
    x.add_argument("--bind", action="append", default=[], metavar="PARAM=TARGET",
                   help="with --python: a target for one of the behaviour's parameters")
    x.set_defaults(fn=cmd_export)

    i = sub.add_parser("import", help="add a library JSON file's HFAs to a project",
                       description="Add the HFAs of a library JSON file to a project (made if missing). The file is "
                       "checked first: if anything in it is wrong, nothing is imported.")
    i.add_argument("project", help="the project file (.hitab), made if missing")
    i.add_argument("library", metavar="IN.json", help="the library JSON file to import")
    i.set_defaults(fn=cmd_import)
