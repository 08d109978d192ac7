"""A servo hierarchy whose goto starts the wrong way, for the tests of corrections at the level at fault.

The servo scenario's atomic curriculum is servo → approach_ball → goto. The
``goto`` here is built from examples written out from its policy, except its
start transition, which turns right whatever the bearing (two right turns and
one left turn at a bearing nobody meets): when ``approach_ball`` enters
``goto`` with the ball at the left edge of the view, ``goto`` turns the wrong
way, the ball leaves the view and the parent flip-flops between searching and
approaching. ``approach_ball`` and ``servo`` run their lessons' policies.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitab.model.examples import Example
from hitab.model.jsonfmt import hfa_to_json
from hitab.scenarios import scenario
from hitab.scenarios.base import PolicyView, run_episodes, with_policy
from hitab.store.project import Project
from hitab.teach.levels import started_here
from hitab.teach.session import Session

D, B = "distance_to(T)", "bearing_to(T)"


def servo_session(tmp: Path) -> tuple[Any, Session]:
    """The servo scenario (atomic) and a session whose library holds the goto above and the two oracles."""
    sc = scenario("servo", "atomic")
    goto, approach, servo = sc.curriculum
    s = Session(Project.open(tmp / "servo.hitab"), sc.make_world(0), basics=sc.library(), seed=0)
    h = goto.hfa
    s.new_hfa(h.name, h.states, h.features, parameters=h.parameters, bindings=goto.bindings)
    rows = []
    for state in ("forward", "left", "right"):
        for d in (0.2, 0.35, 0.45, 1.0, 2.0, 4.0):
            for b in (-2.5, -1.5, -0.8, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.8, 1.5, 2.5):
                f = {D: d, B: b}
                rows.append(Example("goto", state, goto.policy(PolicyView("goto", state, f)), f))
    for b, to in ((-1.5, "right"), (-1.2, "right"), (1.2, "left")):
        rows.append(Example("goto", "start", to, {D: 3.0, B: b}))
    s.project.add_examples(rows)
    s.save()
    s.stop_training()
    for lesson in (approach, servo):
        oracle = with_policy(lesson)
        s.library.add(oracle)
        s.project.put_definition(oracle.name, hfa_to_json(oracle))
    return sc, s


def rate(sc: Any, s: Session) -> float:
    """servo's success rate over 20 fixed episodes, as the library runs it now."""
    return run_episodes(sc, s.library, "servo", episodes=20, first_seed=0, batch=20).rate


def until_goto_started_wrong(s: Session, ticks: int = 200) -> tuple[str, dict[str, float], str, int]:
    """Test servo, episode after episode, until goto (level 2) has just started, and started the wrong way."""
    sc = scenario("servo", "atomic")
    s.train("servo")
    s.testing()
    for seed in range(1, 20):
        s.use_world(sc.make_world(seed), seed=seed)
        for _ in range(ticks):
            s.step()
            got = started_here(s, 2)
            if got is not None and got[0] == "goto":
                want = sc.curriculum[0].policy(PolicyView("goto", "start", got[1]))
                if want != got[2]:
                    return got
    raise AssertionError("goto never started the wrong way")
