"""The trainer over a team's whole world, without a browser: what a taught project opens to, the world
command, and the HFA trained at a level of coordinators running on every coordinator of that level."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from hitab.errors import HitabError
from hitab.model.examples import Mode
from hitab.web.frames import decode_frame
from hitab.web.protocol import parse
from hitab.web.server import Trainer


def _do(trainer: Trainer, cmd: str, **fields: Any) -> dict[str, Any]:
    """Apply one driver command as the page's socket would; the reply."""
    out, _ = trainer._apply(parse(json.dumps({"cmd": cmd, **fields})))
    return out


def _runs(trainer: Trainer, level: int) -> list[str | None]:
    team = trainer.session.team
    assert team is not None
    rt = team.layer(level)
    return [rt.behaviour_of(u) for u in range(rt.n)]


def test_a_taught_l4_project_opens_testing_its_whole_task_on_every_top_coordinator(
    make_trainer: Callable[..., Trainer], taught: Callable[..., Path],
) -> None:
    trainer = make_trainer(None, project=taught("swarm-forage", hierarchy="L4"))
    s = trainer.session
    assert (s.hfa, s.mode, s.level, s.agents_runtime.n) == ("supervise4", Mode.TESTING, 4, 3125)
    assert _runs(trainer, 4) == ["supervise4"] * 5
    assert trainer.opening == ("supervise4, the whole task, is taught: testing it on the whole field, every "
                               "coordinator of level 4 runs it (5 of 5)")
    for _ in range(3):
        trainer._tick(False)
    for level in (1, 2, 3):  # commanded from the top: nobody below stands idle
        assert "idle" not in _runs(trainer, level), level
    # Check episodes are judged for the world's own agents: a coordinator's frame promises none.
    head = decode_frame(trainer._frame())
    assert head["hfa"] == "supervise4" and "checks" not in head
    # Who is whose is read once per version (/api/team), not carried by each frame of 3,125 foragers.
    rev = head["team_rev"]
    assert "team" not in head and int.from_bytes(trainer._last_frame[4:8], "little") < 4000  # the JSON header
    team = trainer.team_doc()
    assert (team["n"], len(team["roles"]), len(team["group_roles"]), team["rev"]) == (3125, 3125, 625, rev)
    assert team["groups"][:6] == [0, 0, 0, 0, 0, 1] and max(team["groups"]) == 624
    trainer._tick(False)
    assert decode_frame(trainer._frame())["team_rev"] == rev  # the same team: the same version
    assert s.team is not None
    s.team.move(0, [0], 1)  # type: ignore[attr-defined]
    assert decode_frame(trainer._frame())["team_rev"] == rev + 1 and trainer.team_doc()["groups"][0] == 1
    # Into the lesson's own world and back: the HFA, its mode and its coordinator stay, the whole field runs it.
    assert _do(trainer, "world", own=True)["text"] == "supervise4's own world: 625 agents (Whole field goes back)"
    assert (s.hfa, s.mode, s.agents_runtime.n) == ("supervise4", Mode.TESTING, 625)
    assert trainer.team_doc()["n"] == 625 and decode_frame(trainer._frame())["team_rev"] == rev + 2
    assert _do(trainer, "world", own=False)["text"] == "the whole field: 3125 agents; supervise4 goes on"
    assert (s.hfa, s.mode, s.agents_runtime.n) == ("supervise4", Mode.TESTING, 3125)
    assert _runs(trainer, 4) == ["supervise4"] * 5
    # Another top coordinator: the same HFA goes on being trained there.
    assert _do(trainer, "select", level=4, index=2)["text"] == "training supervise4 on coordinator 2 of level 4"
    assert (s.hfa, s.agent) == ("supervise4", 2)


def test_the_world_command_needs_a_lesson_with_a_world_of_its_own(make_trainer: Callable[..., Trainer]) -> None:
    trainer = make_trainer("servo")
    with pytest.raises(HitabError, match="no lesson is trained, so there is no world of its own here"):
        _do(trainer, "world", own=True)
    assert _do(trainer, "world", own=False)["text"] == "the whole field: 1 agent"


def test_the_trained_level_runs_it_by_role_and_the_levels_above_stand_idle(
    make_trainer: Callable[..., Trainer], taught: Callable[..., Path],
) -> None:
    # Two rooms side by side: each has a pool, a crew for box0 and a crew for box1 at level 1.
    trainer = make_trainer(None, project=taught("forage"), agents=2)
    s = trainer.session
    assert (s.hfa, s.level) == ("forage", 2) and _runs(trainer, 2) == ["forage", "forage"]
    for _ in range(3):
        trainer._tick(False)
    _do(trainer, "train", name="crew", lesson="crew", bindings={"B": "box0"})
    assert (s.hfa, s.level, s.agent) == ("crew", 1, 1)
    team = s.team
    assert team is not None
    roles = [team.role_of(1, u) for u in range(6)]
    assert roles == ["pool", "box0", "box1"] * 2
    runs = _runs(trainer, 1)
    assert [u for u in range(6) if runs[u] == "crew"] == [1, 4], runs  # box0's crews only
    assert _runs(trainer, 2) == ["idle", "idle"]


def test_a_lesson_s_own_world_is_entered_only_when_asked(make_trainer: Callable[..., Trainer]) -> None:
    # forage: six robots in one room; search's lesson has a world of its own (one scout), explore's none.
    trainer = make_trainer("forage")
    s = trainer.session
    cards = {t["name"]: t["own_world"] for t in trainer.library_doc()["templates"]}
    assert cards == {"search": True, "reach": True, "explore": False, "crew": True, "forage": False}
    search = next(t for t in trainer.library_doc()["templates"] if t["name"] == "search")
    spec = {k: search[k] for k in ("name", "parameters", "bindings")}
    spec["states"] = [{k: st[k] for k in ("name", "behaviour", "bindings")}
                      for st in search["states"] if st["name"] != "start"]
    spec["features"] = search["features"]
    _do(trainer, "new_hfa", **spec, lesson="search")
    assert (s.hfa, s.agents_runtime.n, trainer._world_facts()) == ("search", 6, {"lesson": None, "own": "search"})
    # Asked for: into its own world, the HFA trained staying.
    _do(trainer, "train", name="search", lesson="search", own_world=True)
    assert (s.hfa, s.agents_runtime.n, trainer._world_facts()["lesson"]) == ("search", 1, "search")
    # Trained again without asking: it stays where it is taught.
    _do(trainer, "train", name="search", lesson="search")
    assert (s.agents_runtime.n, trainer._world_facts()["lesson"]) == (1, "search")
    # A lesson with no world of its own is refused one, and nothing changes.
    with pytest.raises(HitabError, match="explore has no world of its own here"):
        _do(trainer, "train", name="search", lesson="explore", own_world=True)
    assert (s.hfa, s.level, s.agents_runtime.n) == ("search", 0, 1)
    # Another lesson, not asked into its own world, leaves search's for the whole one.
    _do(trainer, "train", name="search", lesson="reach")
    assert (s.agents_runtime.n, trainer._world_facts()["lesson"]) == (6, None)


def test_an_hfa_made_for_coordinators_keeps_its_level_though_it_reads_only_done(
    make_trainer: Callable[..., Trainer],
) -> None:
    # Its one state is a robot's behaviour and it reads only done: the robots' own HFA, or their coordinator's?
    trainer = make_trainer("forage")
    _do(trainer, "select", level=1, index=0)
    _do(trainer, "new_hfa", name="halt_all", states=[{"name": "halt", "behaviour": "stop"}],
        features=[{"feature": "done"}])
    _do(trainer, "save", name="halt_crew")  # saved under another name: the same level
    _do(trainer, "select", level=0, index=0)
    _do(trainer, "new_hfa", name="halt_one", states=[{"name": "halt", "behaviour": "stop"}],
        features=[{"feature": "done"}])
    levels = {h["name"]: h["level"] for h in trainer.library_doc()["hfas"]}
    assert (levels["halt_crew"], levels["halt_one"]) == (1, 0), levels
    # Kept in the project: opened again, the library says the same.
    path = trainer.session.project.path
    trainer.session.close()
    again = make_trainer("forage", project=path)
    assert {h["name"]: h["level"] for h in again.library_doc()["hfas"]}["halt_crew"] == 1
