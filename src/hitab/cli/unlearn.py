"""``hitab why`` and ``hitab unlearn``: the examples behind a decision, and unlearning, over a project file."""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

from hitab.cli._project import known_hfa, known_state, open_project
from hitab.errors import SessionError, unknown_name

__all__ = ["add_commands"]


def _features(pairs: list[str], columns: list[str], where: str) -> dict[str, float]:
    out: dict[str, float] = {}
    for p in pairs:
        name, eq, value = p.partition("=")
        if not eq or not name:
            raise SessionError(f"--feature takes COLUMN=VALUE, e.g. 'distance_to(ball)=2.5'. Got {p!r} instead.")
        if name not in columns:
            raise SessionError(f"--feature: {unknown_name('feature column', name, columns, where=where)}")
        try:
            out[name] = float(value)
        except ValueError:
            raise SessionError(f"--feature {name!r}: expected a number, got {value!r}") from None
    return out


def _plain(doc: Any) -> Any:
    if isinstance(doc, float) and math.isnan(doc):
        return None
    if isinstance(doc, dict):
        return {k: _plain(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [_plain(v) for v in doc]
    return doc


def _table(rows: list[dict[str, Any]]) -> None:
    for r in rows:
        feats = ", ".join(f"{k}={v:g}" for k, v in r["features"].items())
        verdict = r.get("verdict") or ("mistake" if r.get("noise") else "")
        mark = f" {verdict.upper()}" if verdict in ("mistake", "exception", "confirmed") else ""
        print(f"  #{r['id']:<5} {r['from']} -> {r['to']:<12} distance {r['distance']:<8.3g} weight {r['weight']:<6.3g}"
              f" [{feats}]{mark}")
        print(f"         {r['why']}")
        for reason in r.get("reasons", []):
            print(f"         - {reason}")


def cmd_why(args: argparse.Namespace) -> int:
    from hitab.learn.trainer import column_kinds
    from hitab.teach.projectlib import project_library
    from hitab.teach.unlearning import ProjectContext, why

    with open_project(args.project, readonly=True) as p:
        lib = project_library(p)
        known_state(lib, args.hfa, args.state, args.project)
        cols = column_kinds(lib, lib.hfa(args.hfa))[0]
        feats = _features(args.feature, cols, f"HFA {args.hfa!r} of {args.project}")
        w = why(ProjectContext(p, lib), hfa=args.hfa, state=args.state, features=feats)
    if args.json:
        print(json.dumps(_plain(w.to_json()), allow_nan=False))
        return 0
    print(f"{w.hfa} in {w.state} chooses {w.choice} here ({w.method}: {w.region})")
    _table(list(w.examples))
    return 0


def cmd_unlearn(args: argparse.Namespace) -> int:
    from hitab.model.examples import ExampleKind
    from hitab.teach.projectlib import project_library
    from hitab.teach.unlearning import ProjectContext, restore, unlearn_correction

    with open_project(args.project, readonly=bool(args.dry_run)) as p:
        lib = project_library(p)
        if args.hfa is not None:
            known_hfa(lib, args.hfa, args.project)
        ctx = ProjectContext(p, lib)
        if args.restore:
            got = restore(ctx, hfa=args.hfa)
            print(f"restored {len(got)} unlearned examples" + (f" of {args.hfa}" if args.hfa else ""))
            return 0
        if args.correction is not None:
            ex = p.example(args.correction)
        else:
            found = p.examples(args.hfa, kinds=(ExampleKind.CORRECTION,))
            if not found:
                raise SessionError(f"{args.project}: no active correction" + (f" of {args.hfa!r}" if args.hfa else ""))
            ex = found[-1]
        rep = unlearn_correction(ctx, ex, apply=not args.dry_run, confirm=args.confirm)
    if args.json:
        print(json.dumps(_plain(rep.to_json()), allow_nan=False))
        return 0
    print(f"correction #{ex.id}: {ex.hfa} {ex.from_state} -> {ex.to_state}")
    print(rep.summary())
    print(f"  {rep.fault.why}")
    for r in rep.decision.reasons:
        print(f"  {r}")
    _table(list(rep.suspects))
    return 0


def add_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    w = sub.add_parser("why", help="the examples behind the decision a state's learned function makes",
                       description="Say what the learned function of one state of an HFA chooses for the given "
                       "feature values, and list the examples behind that decision, nearest first. Reads only.")
    w.add_argument("project", help="the project file (.hitab)")
    w.add_argument("--hfa", required=True, help="the HFA (see hitab show PROJECT)")
    w.add_argument("--state", required=True, help="the state whose decision to explain")
    w.add_argument("--feature", action="append", default=[], metavar="COLUMN=VALUE",
                   help="a feature value (missing ones are unknown)")
    w.add_argument("--json", action="store_true", help="print the answer as one JSON object")
    w.set_defaults(fn=cmd_why)

    u = sub.add_parser("unlearn", help="blame and unlearn the examples a correction contradicts (reversible)",
                       description="Find the examples a correction contradicts, decide whether they are mistakes or "
                       "the region was under-sampled, and mark the mistakes unlearned (kept, and brought back by "
                       "--restore).")
    u.add_argument("project", help="the project file (.hitab)")
    u.add_argument("--hfa", help="the latest correction of this HFA (default: the latest of any)")
    u.add_argument("--correction", type=int, metavar="ID", help="the correction example to judge")
    u.add_argument("--confirm", type=int, action="append", default=[], metavar="ID",
                   help="take out this example although the evidence keeps it (a legitimate exception); repeatable")
    u.add_argument("--dry-run", action="store_true", help="report what would be unlearned, change nothing")
    u.add_argument("--restore", action="store_true", help="bring back every unlearned example (of --hfa)")
    u.add_argument("--json", action="store_true", help="print the report as one JSON object")
    u.set_defaults(fn=cmd_unlearn)
