"""``hitab demo`` and ``hitab run``: a scenario taught by its scripted demonstrator, evaluated, run and rendered."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from PIL import Image

from hitab.cli import main
from hitab.scenarios import scenario
from hitab.teach.demo import format_report, run_demo
from hitab.teach.demonstrator import CLASSIC, Demonstrator


def test_demo_servo_json_through_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    project = tmp_path / "servo.hitab"
    assert main(["demo", "servo", "--json", "--seed", "1", "--project", str(project)]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["scenario"] == "servo" and r["episodes"] == 100 and r["monolithic"] is False
    assert r["success_rate"] >= 0.95
    assert list(r["per_hfa"]) == ["approach_ball", "servo"]
    per = r["per_hfa"]
    assert r["examples"] == sum(h["examples"] for h in per.values())
    for h in per.values():
        assert h["examples"] == h["demonstrations"] + h["corrections"] and h["learned"]
        assert h["default_examples"] > 0  # recorded, not counted
    assert r["examples"] < 30
    # hitab run: the saved behaviour in fresh worlds, with a GIF and a PNG of the first episode.
    gif = tmp_path / "servo.gif"
    assert main(["run", str(project), "servo", "--scenario", "servo", "--episodes", "3", "--render", str(gif),
                 "--every", "5"]) == 0
    out = capsys.readouterr().out
    assert "servo on servo: 3/3 episodes succeeded (100%; success as the scenario judges it)" in out
    # Each episode's end, with the count and rate so far; three copies of one world side by side.
    assert "episode 3/3 (seed 0, copy 2 of 3 side by side): success after " in out
    assert "; 3/3 so far (100%)" in out
    # The rendered episode runs alone, so it may last longer than episode 1: the line says why.
    assert "alone in its world: success" in out and "it is not episode 1 above" in out
    # The project remembers its scenario: hitab run needs neither the scenario nor the behaviour.
    assert main(["run", str(project), "--quiet"]) == 0
    assert capsys.readouterr().out == "servo on servo: 1/1 episodes succeeded (100%; success as the scenario judges it)\n"
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames > 3
    with Image.open(gif.with_suffix(".png")) as im:
        assert im.format == "PNG"
    # The project's library is on the arena's basics: export finds them in a fresh process too.
    p = subprocess.run([sys.executable, "-m", "hitab.cli", "export", str(project), str(tmp_path / "lib.json")],
                       capture_output=True, text=True, timeout=120, check=False)
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "lib.json").read_text())
    assert doc["basics"] == "arena" and sorted(doc["behaviours"]) == ["approach_ball", "servo"]
    assert main(["show", str(project), "servo"]) == 0
    assert "HFA servo" in capsys.readouterr().out


def test_demo_monolithic_reports_its_own_figures(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "servo", "--monolithic", "--episodes", "40", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("servo (monolithic, seed 0)")
    assert "servo_flat" in out and "over 40 fresh episodes of servo_flat" in out


def test_cli_errors_name_what_was_wrong(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:  # a usage error: argparse's exit status 2, before any teaching
        main(["demo", "chess", "--quiet"])
    assert e.value.code == 2
    assert "unknown scenario 'chess'" in capsys.readouterr().err
    assert main(["run", str(tmp_path / "none.hitab"), "servo", "--scenario", "servo"]) == 1
    assert "does not exist" in capsys.readouterr().err
    project = tmp_path / "p.hitab"
    assert main(["demo", "servo", "--episodes", "1", "--quiet", "--project", str(project)]) == 0
    capsys.readouterr()
    assert main(["run", str(project), "servo", "--scenario", "servo", "--bind", "T"]) == 1
    assert "--bind takes PARAM=TARGET, such as T=home. Got 'T'." in capsys.readouterr().err
    assert main(["run", str(project), "nothing", "--scenario", "servo"]) == 1
    assert "nothing" in capsys.readouterr().err


def test_demo_as_a_subprocess_prints_per_hfa_and_success() -> None:
    p = subprocess.run([sys.executable, "-m", "hitab.cli", "demo", "servo", "--episodes", "20", "--quiet"],
                       capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr
    assert "approach_ball" in p.stdout and "success rate: " in p.stdout and "total examples: " in p.stdout


def test_format_report_lines() -> None:
    r = {"scenario": "x", "monolithic": False, "seed": 3, "behaviour": "top", "success_rate": 0.5, "episodes": 2,
         "examples": 7, "per_hfa": {"a": {"examples": 7, "demonstrations": 5, "corrections": 2, "rounds": 4,
                                          "learned": True}},
         "seconds": {"teaching": 1.0, "evaluation": 2.0}}
    text = format_report(r)
    assert text.splitlines()[0] == "x (hierarchical, seed 3)"
    assert "success rate: 0.50 over 2 fresh episodes of top" in text and "total examples: 7" in text


def test_demonstrator_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="'budget' must be at least 1"):
        Demonstrator(scenario("servo"), budget=0)
    with pytest.raises(ValueError, match="mistake rate must be in \\[0, 1\\]"):
        Demonstrator(scenario("servo"), mistakes=1.5)


@pytest.mark.slow
def test_patrol_demo_reaches_095_and_the_evade_lesson_takes_few_examples(tmp_path: Path) -> None:
    # The first experiments' protocol teaches until no correction is needed; good enough stops sooner.
    r = run_demo("patrol", seed=0, episodes=100, project=tmp_path / "patrol.hitab", **CLASSIC)
    assert r["success_rate"] >= 0.95, r
    per = r["per_hfa"]
    assert list(per) == ["capture", "return_home", "evade", "patrol"]
    assert per["evade"]["examples"] <= 10  # no oscillation between start and done
    assert all(h["learned"] for h in per.values())
