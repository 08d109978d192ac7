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
    from hitab.cli import example_path

    assert main(["show", str(example_path()), "shuttle", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sorted(doc["behaviours"]) == ["fetch", "shuttle"]


def test_check_ok_and_problems(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hitab.cli import example_path

    assert main(["check", str(example_path())]) == 0
    assert "ok (3 HFAs" in capsys.readouterr().out
    doc = json.loads(example_path().read_text())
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


def _hitab_script() -> Path:
    """The ``hitab`` console script installed beside this interpreter (the entry point users run)."""
    script = Path(sys.executable).with_name("hitab")
    assert script.exists(), f"the hitab entry point is not installed beside {sys.executable}"
    return script


@pytest.mark.parametrize("argv, status", [
    (["--help"], 0),
    (["show"], 0),
    (["show", "nowhere.json"], 1),
    (["show", "--format", "svg"], 2),
    ([], 2),
    (["experiment"], 2),
])
def test_python_m_hitab_is_the_hitab_command(argv: list[str], status: int, tmp_path: Path) -> None:
    ran = [subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
           for cmd in ([str(_hitab_script()), *argv], [sys.executable, "-m", "hitab", *argv])]
    assert [r.returncode for r in ran] == [status, status], [r.stderr for r in ran]
    assert ran[0].stdout == ran[1].stdout
    assert ran[0].stderr == ran[1].stderr


def test_the_cli_modules_public_names_are_pinned() -> None:
    import importlib

    expected = {
        "hitab.cli": ["build_parser", "example_path", "main"],
        "hitab.cli.library": ["EXAMPLE", "PROJECT_SUFFIX", "add_commands", "example_path"],
        "hitab.cli.project": ["add_commands"],
        "hitab.cli.demo": ["add_commands"],
        "hitab.cli.unlearn": ["add_commands"],
        "hitab.cli.serve": ["add_commands", "check_bind", "cmd_serve", "main"],
        "hitab.cli.experiment": ["BACKENDS", "add_commands"],
    }
    for name, names in expected.items():
        mod = importlib.import_module(name)
        assert sorted(mod.__all__) == sorted(names), name
        for n in names:
            assert hasattr(mod, n), f"{name}.{n}"


def test_the_experiment_backends_offered_are_the_runners() -> None:
    from hitab.cli.experiment import BACKENDS
    from hitab.experiments import BACKENDS as RUNNER_BACKENDS

    assert BACKENDS == RUNNER_BACKENDS
