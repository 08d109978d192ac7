"""Teaching a coordinator through a Session: what is saved is what comes back."""

from __future__ import annotations

from pathlib import Path

from teamlib import line_library

import hitab.model as m
import hitab.team as t
from hitab.model.runtime import StateChanged
from hitab.store.project import Project
from hitab.teach import ChildEvent, Session
from hitab.teach.session import load_project_library


def test_a_parameterised_heterogeneous_coordinator_keeps_its_roles_when_saved_and_reloaded(tmp_path: Path) -> None:
    base = line_library()
    base.add_feature(t.all_of("scouts_at_b", "at", {"T": "b"}, role="scout"))
    path = tmp_path / "team.hitab"
    with Project.open(path) as project:
        session = Session(project, m.LineWorld(3, start=[5.0, 5.0, 5.0]), basics=base)
        team = t.Team(session.agents_runtime, [[0, 0, 0]], roles={0: ["scout", "worker", "worker"]})
        session.attach_team(team)
        session.select(1, 0)
        session.new_hfa("mixed", [
            m.State("split", "idle", roles={"scout": ("fetch", {"T": "b"}), "worker": "shuttle"}),
            m.State("home", "fetch", {"T": "home"}),
        ], ["scouts_at_b"])
        session.step(2)
        session.choose("split")
        session.step(3)
        session.choose("home")
        # "b" is bound only in a role: it becomes a parameter there too.
        saved = session.save("mixed_p", {"b": "B", "home": "H"})
        assert saved.parameters == ("B", "H")
        session.close()
    with Project.open(path, readonly=True) as project:
        lib = load_project_library(project, base)
        back = lib.hfa("mixed_p")
    split, home = back.state("split"), back.state("home")
    assert dict(split.roles) == {"scout": ("fetch", {"T": m.Param("B")}), "worker": ("shuttle", {})}
    assert dict(home.bindings) == {"T": m.Param("H")} and not home.roles
    assert back == saved and "mixed" not in lib


def test_a_trained_coordinator_hears_its_childrens_level(tmp_path: Path) -> None:
    """The trace that unlearning reads follows the children's flags through the session's events."""
    s = Session(Project.open(tmp_path / "t.hitab"), m.LineWorld(2, start=[5.0, 6.0]), basics=line_library())
    team = t.Team(s.agents_runtime, [[0, 0]])
    s.attach_team(team)
    heard: list[ChildEvent] = []
    s.subscribe(lambda e: heard.append(e) if isinstance(e, ChildEvent) else None)
    team.assign(0, [0, 1], "fetch", {"T": "b"})
    s.step(3)
    assert heard == [], "training the world's agents: their level is not a child level"
    s.select(1, 0)
    s.new_hfa("watch", [m.State("wait", "idle"), m.State("send", "fetch", {"T": "home"})], ["any_at_b"])
    s.choose("wait")
    s.step(12)
    assert heard and all(e.runtime is s.agents_runtime for e in heard)
    raised = [e.event for e in heard if isinstance(e.event, StateChanged) and e.event.new == "done"]
    assert {e.agent for e in raised} == {0, 1}
    # The trace keeps, for each child that raised a flag, what it saw when it did.
    children = [c for tick in s.trace.ticks for c in tick.children]
    assert {(c[0], c[1], c[2], c[3]) for c in children} == {(0, "fetch", "go", "done"), (1, "fetch", "go", "done")}
    s.close()
