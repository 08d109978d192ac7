"""Kill a process recording examples with SIGKILL at random moments: nothing it reported may be lost."""

from __future__ import annotations

import os
import random
import signal
import sqlite3
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from hitab.model.examples import ExampleStatus
from hitab.store.project import Project

WRITER = Path(__file__).with_name("crash_writer.py")
KILLS = 30

pytestmark = pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL (POSIX)")


def _reported(out: Path) -> tuple[bool, list[int], list[int]]:
    """What the killed writer said: whether it was ready, the ids recorded, the ids undone.

    Only whole lines count: a line cut by the kill was not reported.
    """
    text = out.read_text()
    lines = text.split("\n")[:-1]  # the last piece has no newline: incomplete or empty
    ready = bool(lines) and lines[0] == "ready"
    recorded: list[int] = []
    undone: list[int] = []
    for line in lines[1:]:
        words = line.split()
        if words[0] == "undone":
            undone += map(int, words[1:])
        else:
            recorded += map(int, words)
    return ready, recorded, undone


def _wait_for(out: Path, lines: int, deadline: float) -> bool:
    while time.monotonic() < deadline:
        if out.read_text().count("\n") >= lines:
            return True
        time.sleep(0.002)
    return False


def test_sigkill_at_random_moments_loses_nothing_reported(tmp_path: Path) -> None:
    project = tmp_path / "crash.hitab"
    rng = random.Random(int(os.environ.get("HITAB_CRASH_SEED", "20240611")))
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    started = time.monotonic()
    all_reported: set[int] = set()
    all_undone: set[int] = set()
    mid_recording = 0
    wal_left = 0
    for kill in range(KILLS):
        out = tmp_path / f"out{kill}.txt"
        with open(out, "w") as stdout:
            proc = subprocess.Popen(
                [sys.executable, str(WRITER), str(project)], stdout=stdout, env=env
            )
        try:
            if kill % 4 == 0:
                # Anywhere from start-up on: during interpreter start, creating
                # or opening the project, or the first commits.
                time.sleep(rng.uniform(0.0, 0.3))
            else:
                # Mostly mid-recording: after a random number of reported pairs.
                assert _wait_for(out, rng.randint(1, 40), time.monotonic() + 10), "writer stalled"
                time.sleep(rng.uniform(0.0, 0.01))
            proc.send_signal(signal.SIGKILL)
        finally:
            proc.kill()
            proc.wait(timeout=10)
        assert proc.returncode == -signal.SIGKILL, f"writer exited by itself: {proc.returncode}"

        ready, recorded, undone = _reported(out)
        all_reported |= set(recorded)
        all_undone |= set(undone)
        mid_recording += bool(recorded)
        if not project.exists():
            assert not ready and not all_reported, "reported examples but no file"
            continue

        # First as a reader would, with the killed writer's -wal and -shm
        # still there (unless it died before it first opened the new file).
        wal_left += project.with_name(project.name + "-wal").exists()
        with Project.open(project, readonly=True) as p:
            seen = {e.id for e in p.examples(statuses=None)}
            assert all_reported <= seen, f"kill {kill}: reader misses {sorted(all_reported - seen)}"

        # Then an independent connection: what SQLite itself sees after the crash.
        raw = sqlite3.connect(project)
        try:
            assert raw.execute("PRAGMA integrity_check").fetchall() == [("ok",)]
            rows = raw.execute("SELECT id, pair, status FROM examples").fetchall()
        finally:
            raw.close()
        in_file = {i for i, _, _ in rows}
        missing = all_reported - in_file
        assert not missing, f"kill {kill}: reported ids missing from the file: {sorted(missing)}"
        statuses = {i: s for i, _, s in rows}
        assert all(statuses[i] == ExampleStatus.UNDONE.value for i in all_undone)
        # A pair is one transaction: it is in the file whole or not at all.
        sizes = Counter(p for _, p, _ in rows)
        assert set(sizes.values()) <= {2}, f"kill {kill}: half-recorded pairs {sizes}"
        with Project.open(project) as p:
            assert p.count(statuses=None) == len(rows)
            assert p.integrity_check() == []

    elapsed = time.monotonic() - started
    print(
        f"{KILLS} SIGKILLs in {elapsed:.1f} s, {mid_recording} while recording; "
        f"{len(all_reported)} reported examples, all in the file; "
        f"{wal_left} times a reader opened it with the writer's -wal left behind"
    )
    assert mid_recording >= KILLS // 2, "too few kills landed while examples were being recorded"
    assert len(all_reported) > 0
