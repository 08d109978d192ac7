"""``hitab why`` and ``hitab unlearn`` over a project file, through the command's entry point."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import hitab.model as m
from hitab.cli import main
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.store.project import Project
from hitab.teach import Session


def make_project(path: Path) -> list[int]:
    """bounce: from 'right', stays up to 7 and turns at 8+; two keys pressed too early near 5; a correction at 5.3."""
    s = Session(Project.open(path), m.LineWorld(1, start=[5.0]), basics="line")
    s.new_hfa("bounce", ["left", "right"], ["position"])

    def add(frm: str, to: str, x: float, kind: ExampleKind = ExampleKind.DEMONSTRATION) -> list[Example]:
        rows = [Example(hfa="bounce", from_state=frm, to_state=to, features={"position": x}, kind=kind)]
        if frm != to:
            rows.append(Example(hfa="bounce", from_state=to, to_state=to, features={"position": x},
                                kind=ExampleKind.DEFAULT))
        return s.project.add_examples(rows)

    for x in (2.0, 3.0, 4.0, 6.0, 7.0):
        add("right", "right", x)
    for x in (8.0, 8.5, 9.0, 9.5):
        add("right", "left", x)
    for x in (1.0, 1.5, 2.0):
        add("left", "right", x)
    wrong = [e.id for x in (5.0, 5.4) for e in add("right", "left", x)]
    add("right", "right", 5.3, ExampleKind.CORRECTION)
    s.close()
    return [i for i in wrong if i is not None]


def test_why_lists_the_examples_behind_a_decision(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    assert main(["why", str(p), "--hfa", "bounce", "--state", "right", "--feature", "position=9"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("bounce in right chooses left here (c45-leaf: position > ")
    assert "-> left" in out and "distance" in out
    assert main(["why", str(p), "--hfa", "bounce", "--state", "right", "--feature", "position=9", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["choice"] == "left" and {e["to"] for e in doc["examples"]} == {"left"}
    assert main(["why", str(p), "--hfa", "bounce", "--state", "right", "--feature", "speed=1"]) == 1
    assert "unknown feature column 'speed' in HFA 'bounce' of " in capsys.readouterr().err


def test_unlearn_dry_run_then_unlearn_then_restore(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "p.hitab"
    wrong = make_project(p)
    assert main(["unlearn", str(p), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "own-transition at bounce.right (wanted right): noise, would unlearn 4 examples" in out
    with Project.open(p) as proj:
        assert proj.count("bounce", statuses=(ExampleStatus.UNLEARNED,)) == 0
    assert main(["unlearn", str(p), "--hfa", "bounce", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "noise" and sorted(doc["unlearned"]) == sorted(wrong) and doc["applied"]
    with Project.open(p) as proj:
        assert {e.id for e in proj.examples("bounce", statuses=(ExampleStatus.UNLEARNED,))} == set(wrong)
        assert "noise" in proj.status_history(wrong[0])[0].reason
    assert main(["unlearn", str(p), "--restore"]) == 0
    assert capsys.readouterr().out.strip() == "restored 4 unlearned examples"
    with Project.open(p) as proj:
        assert proj.count("bounce", statuses=(ExampleStatus.UNLEARNED,)) == 0
    assert main(["unlearn", str(p), "--correction", str(wrong[0])]) == 1
    assert "not a correction" in capsys.readouterr().err


def test_unlearn_confirms_a_legitimate_exception(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "p.hitab"
    make_project(p)
    with Project.open(p) as proj:  # a third press beside the two: now a group the evidence keeps
        more = proj.add_examples([Example(hfa="bounce", from_state="right", to_state="left",
                                          features={"position": 5.2})])[0].id
    assert main(["unlearn", str(p), "--json", "--dry-run"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["verdict"] == "exception" and doc["unlearned"] == [] and doc["exceptions"]
    assert doc["why"].startswith("a legitimate exception")
    confirm = [a for i in doc["exceptions"] for a in ("--confirm", str(i))]
    assert main(["unlearn", str(p), *confirm]) == 0
    out = capsys.readouterr().out
    assert "noise, unlearned" in out and "CONFIRMED" in out
    with Project.open(p) as proj:
        assert {e.id for e in proj.examples("bounce", statuses=(ExampleStatus.UNLEARNED,))} >= set(doc["exceptions"])
        assert more is not None
