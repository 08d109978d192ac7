"""How many examples per second the project store commits, against bare sqlite3 in the same run.

Usage: ``python benchmarks/store.py [--pairs N] [--dir DIR]``. Every pair is
one durable commit (WAL, ``synchronous=FULL``), as a teaching session records
them; the baseline is the same rows inserted with the same settings through
bare ``sqlite3``, so the ratio is what the Project's checks, pair ids, status
sequence and locking cost. The disk (its fsync) dominates both.
"""

from __future__ import annotations

import argparse
import math
import sqlite3
import tempfile
import time
from pathlib import Path

from hitab.model.examples import Example, ExampleKind
from hitab.store._codec import encode_features
from hitab.store.project import Project

__all__ = ["main"]


def _features(i: int) -> dict[str, float]:
    return {f"f{k}": (math.nan if k == 3 else i * 0.5 + k) for k in range(8)}


def _pair(i: int) -> list[Example]:
    f = _features(i)
    return [
        Example("bench", "start", "go", f, tick=i, created=1.0),
        Example("bench", "go", "go", f, kind=ExampleKind.DEFAULT, tick=i, created=1.0),
    ]


def baseline(path: Path, pairs: int) -> float:
    """Seconds for bare sqlite3 to commit ``pairs`` pairs, one transaction each."""
    db = sqlite3.connect(path, isolation_level=None)
    db.execute("PRAGMA journal_mode = WAL")
    db.execute("PRAGMA synchronous = FULL")
    db.execute(
        "CREATE TABLE examples (id INTEGER PRIMARY KEY AUTOINCREMENT, hfa TEXT, from_state TEXT,"
        " to_state TEXT, features TEXT, kind TEXT, agent INTEGER, tick INTEGER, episode INTEGER,"
        " pair INTEGER, created REAL, status TEXT)"
    )
    start = time.perf_counter()
    for i in range(pairs):
        db.execute("BEGIN IMMEDIATE")
        for ex in _pair(i):
            db.execute(
                "INSERT INTO examples (hfa, from_state, to_state, features, kind, agent, tick,"
                " episode, pair, created, status) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    ex.hfa,
                    ex.from_state,
                    ex.to_state,
                    encode_features(ex.features),
                    ex.kind.value,
                    ex.agent,
                    ex.tick,
                    ex.episode,
                    i + 1,
                    ex.created,
                    ex.status.value,
                ),
            )
        db.execute("COMMIT")
    elapsed = time.perf_counter() - start
    db.close()
    return elapsed


def project_pairs(path: Path, pairs: int) -> float:
    """Seconds for Project.add_examples to commit ``pairs`` pairs, one call each."""
    with Project.create(path) as project:
        start = time.perf_counter()
        for i in range(pairs):
            project.add_examples(_pair(i))
        return time.perf_counter() - start


def project_batch(path: Path, pairs: int) -> float:
    """Seconds to commit the same examples in one call (as an import does)."""
    batch = [ex for i in range(pairs) for ex in _pair(i)]
    with Project.create(path) as project:
        start = time.perf_counter()
        project.add_examples(batch)
        return time.perf_counter() - start


def open_time(path: Path, *, check: bool) -> float:
    start = time.perf_counter()
    Project.open(path, check=check).close()
    return time.perf_counter() - start


def main() -> None:
    """Run the benchmark and print examples/s and ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=2000)
    parser.add_argument(
        "--dir", type=Path, default=None, help="where to put the files (a real disk)"
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        d = Path(tmp)
        n = 2 * args.pairs
        # fsync times wander with whatever else uses the disk: alternate the
        # runs and keep each one's best of three, so the ratio compares like with like.
        base = ours = batch = math.inf
        for r in range(3):
            base = min(base, baseline(d / f"base{r}.db", args.pairs))
            ours = min(ours, project_pairs(d / f"pairs{r}.hitab", args.pairs))
            batch = min(batch, project_batch(d / f"batch{r}.hitab", args.pairs))
        checked = open_time(d / "pairs0.hitab", check=True)
        unchecked = open_time(d / "pairs0.hitab", check=False)
        print(f"{n} examples in {args.pairs} pairs, each pair one durable commit (best of 3):")
        print(f"  bare sqlite3 (baseline)   {n / base:10.0f} examples/s")
        print(
            f"  Project.add_examples      {n / ours:10.0f} examples/s   ratio {base / ours:.2f} of baseline"
        )
        print(
            f"  one call with all of them {n / batch:10.0f} examples/s   ratio {base / batch:.2f} of baseline"
        )
        print(
            f"opening that project: {checked * 1000:.1f} ms with quick_check, "
            f"{unchecked * 1000:.1f} ms without (ratio {checked / unchecked:.1f})"
        )


if __name__ == "__main__":
    main()
