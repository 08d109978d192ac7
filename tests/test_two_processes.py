"""Two processes on one project, for real: a trainer and the CLI, two trainers, two commands at once.

The defined behaviour (README, "When something goes wrong"): a process that
changes the library (``hitab serve``, ``learn``, ``import``, ``demo
--project``) claims the project; while a trainer holds it, the others are
refused at once with one line saying who holds it; a short command waits for
another short one; readers (``examples``, ``export``, ``show``, ``run``) go
on at any time and see only committed data; a claim dies with its process,
however it dies. Never a corrupted or half-written library.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hitab.cli import example_path
from hitab.store.inuse import holder, inuse_path
from hitab.store.project import Project

HITAB = str(Path(sys.executable).with_name("hitab"))
START_TIMEOUT = 120.0


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _hitab(*args: str, cwd: Path, timeout: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([HITAB, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


class Served:
    """``hitab serve`` in its own process, up and answering."""

    def __init__(self, project: Path, cwd: Path) -> None:
        self.port = _free_port()
        self.proc = subprocess.Popen([HITAB, "serve", str(project), "--scenario", "line", "--port", str(self.port)],
                                     cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + START_TIMEOUT
        assert self.proc.stdout is not None
        while True:
            line = self.proc.stdout.readline()
            if line.startswith("open http://"):
                break
            if not line and self.proc.poll() is not None:
                raise AssertionError(f"hitab serve did not start: {self.proc.stderr.read()}")  # type: ignore[union-attr]
            if time.monotonic() > deadline:
                raise AssertionError("hitab serve did not start in time")

    def drive(self, messages: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """Send commands as the driving page; the replies."""
        from websockets.sync.client import connect

        replies = []
        with connect(f"ws://127.0.0.1:{self.port}/ws", max_size=None, open_timeout=30) as ws:
            for i, m in enumerate([{"cmd": "hello", "drive": True}, *messages]):
                ws.send(json.dumps({**m, "id": i}))
                while True:
                    raw = ws.recv(timeout=30)
                    if isinstance(raw, bytes):
                        continue
                    doc = json.loads(raw)
                    if doc.get("id") == i:
                        replies.append(doc)
                        break
        return replies[1:]

    def stop(self, sig: int = signal.SIGINT) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout=60)
        finally:
            for f in (self.proc.stdout, self.proc.stderr):
                if f is not None:
                    f.close()


@pytest.fixture
def trainer(tmp_path: Path) -> Iterator[Served]:
    s = Served(tmp_path / "p.hitab", tmp_path)
    try:
        yield s
    finally:
        s.stop()


TEACH = [
    {"cmd": "new_hfa", "name": "bounce", "states": [{"name": "left"}, {"name": "right"}],
     "features": [{"feature": "position"}]},
    {"cmd": "choose", "state": "right"}, {"cmd": "step", "n": 4}, {"cmd": "choose", "state": "left"},
    {"cmd": "step", "n": 2}, {"cmd": "choose", "state": "right"},
]


def _one_error_line(r: subprocess.CompletedProcess[str]) -> str:
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    return lines[0]


def test_the_cli_beside_a_running_trainer(trainer: Served, tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    replies = trainer.drive(TEACH)
    assert all(r["type"] == "ok" for r in replies), replies
    who = holder(p)
    assert who is not None and who.command.startswith("hitab serve") and who.pid == trainer.proc.pid
    lib = tmp_path / "in.json"
    lib.write_text(example_path().read_text())
    before = p.read_bytes()

    # Readers go on, and see what the trainer recorded.
    r = _hitab("examples", str(p), "--format", "jsonl", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(rows) == 6 and {x["hfa"] for x in rows} == {"bounce"}
    r = _hitab("export", str(p), str(tmp_path / "out.json"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "bounce" in json.loads((tmp_path / "out.json").read_text())["behaviours"]

    # Writers are refused at once, naming the trainer; the file is as it was.
    for argv in (["learn", str(p)], ["import", str(p), str(lib)], ["demo", "servo", "--project", str(p)]):
        t0 = time.monotonic()
        r = _hitab(*argv, cwd=tmp_path)
        line = _one_error_line(r)
        assert r.returncode == 1 and r.stdout == "", (argv, r.stdout)
        assert line.startswith(f"hitab: error: {p}: is in use by hitab serve (port {trainer.port}) "
                               f"(pid {trainer.proc.pid}"), line
        assert "stop that trainer first" in line
        assert time.monotonic() - t0 < 60, "a refusal waited for a trainer"
    assert p.read_bytes() == before

    # A second trainer on the same file: refused before it serves or prints anything.
    second = _free_port()
    r = _hitab("serve", str(p), "--port", str(second), cwd=tmp_path)
    line = _one_error_line(r)
    assert r.returncode == 1 and r.stdout == "" and "is in use by hitab serve" in line, r
    with socket.socket() as s:
        s.bind(("127.0.0.1", second))  # the refused trainer left its port free

    # The trainer still works, then stops; its claim goes with it.
    assert trainer.drive([{"cmd": "step", "n": 1}])[0]["type"] == "ok"
    assert trainer.stop() == 130  # Ctrl+C: uvicorn shuts down, hitab closes the project and exits
    assert holder(p) is None and not inuse_path(p).exists()
    r = _hitab("learn", str(p), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with Project.open(p, readonly=True) as proj:
        assert proj.integrity_check() == []
        assert proj.count("bounce") == 6


def test_a_killed_trainer_leaves_no_claim(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    t = Served(p, tmp_path)
    t.drive(TEACH[:2])
    assert holder(p) is not None
    assert t.stop(signal.SIGKILL) == -signal.SIGKILL
    assert holder(p) is None, "a claim outlived its process"
    r = _hitab("learn", str(p), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    with Project.open(p, readonly=True) as proj:
        assert proj.integrity_check() == [] and proj.count("bounce") == 2


HOLD = """
import sys
from hitab.store.inuse import claim
with claim(sys.argv[1], "hitab learn"):
    print("held", flush=True)
    sys.stdin.readline()  # until the test lets go
"""


def test_a_short_command_waits_for_another(tmp_path: Path) -> None:
    """``hitab import`` while a ``hitab learn`` holds the project: it says it waits, then does its work."""
    p = tmp_path / "p.hitab"
    lib = tmp_path / "in.json"
    lib.write_text(example_path().read_text())
    assert _hitab("import", str(p), str(lib), cwd=tmp_path).returncode == 0
    held = subprocess.Popen([sys.executable, "-c", HOLD, str(p)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            text=True)
    assert held.stdin is not None and held.stdout is not None
    try:
        assert held.stdout.readline() == "held\n"
        imp = subprocess.Popen([HITAB, "import", str(p), str(lib)], cwd=tmp_path, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
        assert imp.stderr is not None
        waiting = imp.stderr.readline()  # it says so, then waits
        assert "is in use by hitab learn" in waiting and "waiting up to" in waiting, waiting
        assert imp.poll() is None, "the import did not wait"
    finally:
        held.stdin.write("\n")
        held.stdin.close()
        held.wait(timeout=60)
        held.stdout.close()
    out, err = imp.communicate(timeout=120)
    assert imp.returncode == 0, err
    assert "Traceback" not in err and "imported 3 HFAs" in out
    with Project.open(p, readonly=True) as proj:
        assert proj.integrity_check() == []
        assert len(proj.definition_history("fetch")) == 2


def test_two_imports_at_once_are_one_after_the_other(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    lib = tmp_path / "in.json"
    lib.write_text(example_path().read_text())
    assert _hitab("import", str(p), str(lib), cwd=tmp_path).returncode == 0
    procs = [subprocess.Popen([HITAB, "import", str(p), str(lib)], cwd=tmp_path, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [pr.communicate(timeout=180) for pr in procs]
    assert [pr.returncode for pr in procs] == [0, 0], outs
    assert all("Traceback" not in err for _, err in outs)
    with Project.open(p, readonly=True) as proj:
        assert proj.integrity_check() == []
        # Every import is one whole version of each HFA: never half of one.
        for name in ("fetch", "shuttle", "patrol_line"):
            assert [v.version for v in proj.definition_history(name)] == [1, 2, 3]


def test_claims_are_per_file_and_per_holder(tmp_path: Path) -> None:
    from hitab.errors import StoreError
    from hitab.store.inuse import claim

    a, b = tmp_path / "a.hitab", tmp_path / "b.hitab"
    with claim(a, "hitab learn"), claim(b, "hitab import"):
        ha, hb = holder(a), holder(b)
        assert ha is not None and ha.command == "hitab learn" and ha.pid == os.getpid()
        assert hb is not None and hb.command == "hitab import"
        with pytest.raises(StoreError, match=r"a\.hitab: is in use by hitab learn \(pid \d+, since "):
            claim(a, "hitab serve", lasting=True)
    assert holder(a) is None and not inuse_path(a).exists() and not inuse_path(b).exists()
