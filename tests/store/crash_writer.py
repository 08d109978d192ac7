"""Crash-test subprocess: records example pairs into a project until it is killed.

Usage: ``python crash_writer.py PROJECT``. Prints ``ready`` once the project
is open, then one line per recorded pair, ``<id> <id>``, printed and flushed
only after ``add_examples`` returned, i.e. after the commit. Every tenth pair
it also undoes the pair before it and prints ``undone <id> <id>`` after
``set_status`` returned. The test kills it with SIGKILL and checks the file.
"""

from __future__ import annotations

import math
import sys

from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store.project import Project

__all__ = ["main"]


def main(path: str) -> None:
    """Record pairs into the project at ``path`` forever."""
    with Project.open(path) as project:
        print("ready", flush=True)
        n = project.count(statuses=None)
        previous: list[Example] = []
        while True:
            features = {"x": float(n), "angle": n * 0.1 % math.tau, "gap": math.nan}
            transition = Example("crash", "start", "go", features, agent=n % 3, tick=n)
            default = Example("crash", "go", "go", features, kind=ExampleKind.DEFAULT, tick=n)
            recorded = project.add_examples([transition, default])
            print(" ".join(str(e.id) for e in recorded), flush=True)
            if n % 10 == 9 and previous:
                ids = [e.id for e in previous if e.id is not None]
                project.set_status(ids, ExampleStatus.UNDONE, reason="crash test undo")
                print("undone", *ids, flush=True)
            previous = recorded
            n += 1


if __name__ == "__main__":
    main(sys.argv[1])
