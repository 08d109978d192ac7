"""The hitab command, through its entry point."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hitab.cli import main


def test_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    assert "show" in capsys.readouterr().out


def test_show_builtin_example_in_every_format(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("HFA patrol_line") and "HFA shuttle(A, B)" in out and "to_a           fetch(A)" in out
    assert main(["show", "--format", "dot"]) == 0
    assert capsys.readouterr().out.startswith('digraph "patrol_line"')
    assert main(["show", "--format", "mermaid"]) == 0
    assert "subgraph shuttle" in capsys.readouterr().out


def test_show_json_contains_the_hfa_and_what_it_runs(capsys: pytest.CaptureFixture[str]) -> None:
    from hitab.cli import _example_path

    assert main(["show", str(_example_path()), "shuttle", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sorted(doc["behaviours"]) == ["fetch", "shuttle"]


def test_check_ok_and_problems(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hitab.cli import _example_path

    assert main(["check", str(_example_path())]) == 0
    assert "ok (3 HFAs" in capsys.readouterr().out
    doc = json.loads(_example_path().read_text())
    doc["behaviours"]["fetch"]["states"][1]["behaviour"] = "fly"
    doc["behaviours"]["shuttle"]["features"][0] = {"feature": 3}
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr()
    assert "$.behaviours.shuttle.features[0].feature: expected a string, got a number" in out.out
    assert "$.behaviours.fetch: unknown behaviour 'fly'" in out.out
    assert "3 problems" in out.err  # fetch, shuttle, and patrol_line which runs them


def test_errors_are_one_line_not_a_traceback(tmp_path: Path) -> None:
    f = tmp_path / "x.json"
    f.write_text("{not json")
    r = subprocess.run([sys.executable, "-m", "hitab.cli", "show", str(f)], capture_output=True, text=True)
    assert r.returncode == 1
    assert r.stderr.startswith(f"hitab: error: {f}: $: not valid JSON") and "Traceback" not in r.stderr
