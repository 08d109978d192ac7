"""Check episodes for a person: a testing episode succeeds by the lesson's success test, fails on a correction,
a new episode or its ticks running out; three in a row make the lesson ready; the counts stay in the project."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitab.model.examples import Mode
from hitab.model.jsonfmt import hfa_to_json
from hitab.scenarios import scenario
from hitab.scenarios.base import with_policy
from hitab.store.project import Project
from hitab.teach.checks import CheckEpisodes, Verdict, check_count
from hitab.teach.session import Session


def _servo(tmp: Path) -> tuple[Any, Session, CheckEpisodes, list[Verdict]]:
    """servo (basic) with approach_ball and servo running their lessons' policies, and its checks followed."""
    sc = scenario("servo")
    s = Session(Project.open(tmp / "p.hitab"), sc.make_world(0), basics=sc.library(), seed=0)
    for lesson in sc.curriculum:
        oracle = with_policy(lesson)
        s.library.add(oracle)
        s.project.put_definition(oracle.name, hfa_to_json(oracle))
    heard: list[Verdict] = []
    checks = CheckEpisodes(s, sc, {les.name: les for les in sc.curriculum}, on_verdict=heard.append)
    s.subscribe(checks.observe)
    return sc, s, checks, heard


def _run(s: Session, checks: CheckEpisodes, ticks: int) -> Verdict | None:
    for _ in range(ticks):
        s.step()
        v = checks.after_tick()
        if v is not None:
            return v
    return None


def test_three_check_episodes_in_a_row_make_a_lesson_ready(tmp_path: Path) -> None:
    _, s, checks, heard = _servo(tmp_path)
    s.train("approach_ball", {"T": "ball"})
    s.testing()
    for n in (1, 2, 3):
        v = _run(s, checks, 600)
        assert v is not None and v.succeeded and "success test held" in v.why, v
        assert (v.count.passed, v.count.in_row, v.count.ready()) == (n, n, n == 3)
        assert _run(s, checks, 20) is None  # one check per episode: it raised done, the next check is the next episode
        s.reset(100 + n)
    assert "ready" in heard[-1].describe() and len(heard) == 3
    s.close()
    with Project.open(tmp_path / "p.hitab") as p:  # the counts stay with the project
        c = check_count(p, "approach_ball")
        assert (c.passed, c.failed, c.in_row) == (3, 0, 3)
        assert check_count(p, "servo").passed == 0


def test_a_correction_or_a_new_episode_fails_the_check_and_the_row_starts_again(tmp_path: Path) -> None:
    _, s, checks, heard = _servo(tmp_path)
    s.train("approach_ball", {"T": "ball"})
    s.testing()
    assert _run(s, checks, 600) is not None and checks.count("approach_ball").in_row == 1
    s.reset(7)
    _run(s, checks, 3)
    assert checks.running == "approach_ball"
    s.correct("search")  # the person had to step in
    assert heard[-1].succeeded is False and heard[-1].why.startswith("corrected at tick")
    assert checks.count("approach_ball").in_row == 0 and s.mode is Mode.TRAINING
    s.testing()
    assert _run(s, checks, 5) is None and checks.running is None  # this episode was judged: no second check in it
    s.reset(8)
    _run(s, checks, 2)
    s.reset(9)  # a new episode before it succeeded
    assert heard[-1].why == "a new episode began before it succeeded" and not heard[-1].succeeded
    c = checks.count("approach_ball")
    assert (c.passed, c.failed, c.in_row) == (1, 2, 0)


def test_training_without_a_correction_leaves_the_check_unjudged_and_the_whole_task_uses_the_scenarios_test(
    tmp_path: Path,
) -> None:
    sc, s, checks, heard = _servo(tmp_path)
    s.train("approach_ball", {"T": "ball"})
    s.testing()
    _run(s, checks, 2)
    s.training()  # T, no correction
    assert _run(s, checks, 2) is None and checks.running is None and heard == []
    s.stop_training()
    s.train("servo")  # the whole task: judged by the scenario's success when the task is over
    s.testing()
    v = _run(s, checks, sc.curriculum[-1].episode_ticks + 1)
    assert v is not None and v.hfa == "servo" and v.succeeded == sc.success(s.world, s.agents_runtime, s.agent)
    assert v.succeeded and v.why == "the task's success test held"
