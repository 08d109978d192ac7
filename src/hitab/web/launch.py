"""Everything ``hitab serve`` sets up before serving: the scenario, the world, the project and the session.

``open_trainer`` opens (or creates) a project for a scenario, builds its
world and a ``Session`` over them, lets the scenario prepare the session
(attach a team), and offers the scenario's curriculum as ready "new HFA"
lessons. ``line``, the reference ``LineWorld``'s scenario, runs the
trainer without the arena.
"""

from __future__ import annotations

from pathlib import Path

from hitab.errors import HitabError
from hitab.model.world import World
from hitab.scenarios import scenario_names as _names
from hitab.store.project import Project
from hitab.teach.projectlib import check_library_fits, remember_scenario, scenario_for
from hitab.teach.session import Session
from hitab.web.server import Trainer
from hitab.web.trainer import NEXT_EPISODE_AFTER

__all__ = ["DEFAULT_SCENARIO", "default_project_path", "open_trainer", "scenario_names"]

DEFAULT_SCENARIO = "servo"


def scenario_names() -> list[str]:
    """The scenarios ``hitab serve --scenario`` knows (and ``--env gymnasium:ID``, ``pettingzoo:MODULE``)."""
    return _names()


def default_project_path(scenario: str, folder: str | Path = ".") -> Path:
    """Where ``hitab serve`` keeps a scenario's project when none is named: ``./hitab-servo.hitab``."""
    return Path(folder) / f"hitab-{scenario.replace(':', '-').replace('/', '-')}.hitab"


def open_trainer(
    project: str | Path | None = None,
    *,
    scenario: str | None = None,
    agents: int = 1,
    seed: int = 0,
    tps: float = 10.0,
    max_fps: float = 60.0,
    folder: str | Path = ".",
    hierarchy: str | None = None,
    curriculum: str | None = None,
    next_episode_after: float | None = NEXT_EPISODE_AFTER,
    test_taught: bool = True,
) -> Trainer:
    """A ``Trainer`` over ``project`` (created from the scenario's library when missing) in ``scenario``'s world.

    ``scenario`` (and its curriculum and options, such as swarm-forage's
    ``hierarchy``, L1..L4) default to the ones the project was made for,
    else ``servo``; a project made for another is refused. ``agents`` > 1
    runs that many independent copies of the scenario's world side by side
    (one robot trained, the others free to run what they are given); lessons
    are then taught in the scenario's world rather than in their own.
    ``next_episode_after``: seconds the world holds still on a check
    episode's end before the next episode starts by itself (None: R starts it).
    ``test_taught``: a project that has taught the scenario's whole task opens
    testing it on the whole world (``Trainer.test_whole_task``: in a team, every
    coordinator of its level runs it), so a project left by ``hitab demo`` opens
    showing what it learned.

    Everything that can be refused is refused before the project is written
    to: a project that cannot open in the scenario is left byte for byte as it was.
    """
    if agents < 1:
        raise HitabError(f"--agents must be at least 1. Got {agents}.")
    path = Path(project) if project is not None else None
    options = {"hierarchy": hierarchy}
    if path is not None and path.exists():
        with Project.open(path, readonly=True) as p:
            record = scenario_for(p, scenario, curriculum=curriculum, options=options, default=DEFAULT_SCENARIO)
            sc = record.make()
            check_library_fits(p, sc)
    else:
        record = scenario_for(None, scenario, curriculum=curriculum, options=options, default=DEFAULT_SCENARIO)
        sc = record.make()
    if path is None:
        name = record.name + "".join(f"-{v}" for v in record.options.values())
        path = default_project_path(name, folder)

    def make(s: int) -> World:
        return sc.render_world(s, copies=agents)  # an environment draws the page's picture itself

    world = make(seed)
    proj = Project.open(path)
    try:
        remember_scenario(proj, sc)
        session = Session(proj, world, basics=sc.library(), seed=seed)
        sc.prepare_session(session)
    except BaseException:
        proj.close()
        raise
    trainer = Trainer(
        session, scenario=sc, tps=tps, max_fps=max_fps, seed=seed, project_path=str(path.resolve()),
        make_world=make, lesson_worlds=agents == 1, next_episode_after=next_episode_after,
    )
    if test_taught:
        try:
            trainer.test_whole_task()
        except BaseException:
            proj.close()
            raise
    return trainer

