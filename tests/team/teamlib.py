"""Team tests' shared setups: a small library on the reference world (agents shuttle, coordinators recall them),
and a swarm-forage group whose coordinator recalls it too early because a forager said done too early."""

from __future__ import annotations

from pathlib import Path

import hitab.model as m
import hitab.team as t
from hitab.model.examples import Example, ExampleKind
from hitab.store.project import Project
from hitab.teach import Session


def line_library() -> m.Library:
    lib = m.basics("line")
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"],
                  parameters=("T",),
                  transitions={"start": m.Rules([], otherwise="go"), "go": m.Rules([("done", "done")])}))
    lib.add(m.HFA("shuttle", [m.State("to_a", "fetch", {"T": "a"}), m.State("to_b", "fetch", {"T": "b"})], ["done"],
                  transitions={"start": m.Rules([], otherwise="to_a"), "to_a": m.Rules([("done", "to_b")]),
                               "to_b": m.Rules([("done", "to_a")])}))
    lib.add_feature(t.any_of("any_at_b", "at", {"T": "b"}))
    lib.add_feature(t.all_of("all_home", "at", {"T": "home"}))
    lib.add(m.HFA("boss", [m.State("work", "shuttle"), m.State("recall", "fetch", {"T": "home"})],
                  ["any_at_b", "all_home"],
                  transitions={"start": m.Rules([], otherwise="work"), "work": m.Rules([("any_at_b", "recall")]),
                               "recall": m.Rules([("all_home", "work")])}))
    return lib


def show(team: t.Team, level: int, unit: int) -> str:
    return " / ".join(f"{b}:{s}" for b, s in team.stack(level, unit))


SA, SD, DX, SEE = "someone_attached", "someone_done", "distance_to(X)", "can_see_box"


def helping(dx: float, see: float = 0.0, done: float = 0.0, failed: float = 0.0) -> dict[str, float]:
    return {DX: dx, SEE: see, "done": done, "failed": failed}


def swarm_group(path: Path, session: Session | None = None) -> tuple[Session, list[int]]:
    """swarm-forage's control lesson: a group of five foragers and its coordinator, as a person left them;
    the session (at ``path``, or ``session``) trains the coordinator; the ids of the three wrong presses.

    ``help`` (the foragers') and ``control_forage`` (the coordinator's) are taught from examples, the rest
    runs the scenario's own rules. Three presses of done while the forager was still on its way to the call,
    36-42 m from it, gave help a band where it says done too early; the coordinator learned "help until
    someone is done", never having been shown someone done while a member still holds the box.
    """
    from hitab.scenarios import scenario
    from hitab.teach.projectlib import ruled_project

    sc = scenario("swarm-forage")
    control = next(lesson for lesson in sc.curriculum if lesson.name == "control_forage")
    if session is None:
        s = Session(Project.open(ruled_project(path, sc)), control.make_world(0), basics=sc.library(), seed=0)
        sc.prepare_session(s)
    else:
        s = session  # a session over such a project already (a trainer's): moved into the lesson's world
        s.use_world(control.make_world(0), seed=0)

    def press(hfa: str, frm: str, to: str, features: dict[str, float],
              kind: ExampleKind = ExampleKind.DEMONSTRATION) -> list[int]:
        rows = [Example(hfa=hfa, from_state=frm, to_state=to, features=features, kind=kind)]
        if frm != to and to not in ("done", "failed"):  # nothing is recorded from a flag state
            rows.append(Example(hfa=hfa, from_state=to, to_state=to, features=features, kind=ExampleKind.DEFAULT))
        return [e.id for e in s.project.add_examples(rows) if e.id is not None]

    for dx in (10.0, 20.0, 30.0, 35.0, 50.0, 60.0, 70.0, 80.0):
        press("help", "start", "go", helping(dx))
    for dx in (5.0, 8.0, 11.0):
        press("help", "go", "collect", helping(dx, see=1.0))
    for _ in range(2):
        press("help", "go", "done", helping(-1.0))  # the call is gone
        press("help", "collect", "done", helping(2.0, see=1.0, done=1.0))
        press("help", "collect", "go", helping(6.0, see=1.0, failed=1.0))
    wrong = [i for dx in (38.0, 40.0, 42.0) for i in press("help", "go", "done", helping(dx))]
    s.learn("help")
    press("control_forage", "start", "forage", {SA: 0.0, SD: 0.0})
    for _ in range(2):
        press("control_forage", "forage", "help", {SA: 1.0, SD: 0.0})
        press("control_forage", "help", "forage", {SA: 0.0, SD: 1.0})
        press("control_forage", "help", "help", {SA: 0.0, SD: 0.0}, ExampleKind.CORRECTION)
    s.learn("control_forage")
    s.select(1, 0)
    s.train("control_forage")
    return s, wrong


def until_recalled(s: Session, ticks: int) -> list[str]:
    """Test from a fresh episode until the coordinator leaves help while a member still holds the box."""
    seen = []
    for _ in range(ticks):
        f = s.runtime.features(s.agent)
        seen.append(f"{s.runtime.tick} {s.state()} -> {s.next_state()} {f}")
        if s.state() == "help" and s.next_state() == "forage" and f[SA] == 1.0:
            break
        s.step(force=True)  # a paused session (a trainer's, while its page waits) steps too
    return seen
