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
from hitab.scenarios import scenario as get_scenario
from hitab.scenarios import scenario_names as _names
from hitab.store.project import Project
from hitab.teach.session import Session
from hitab.web.server import Trainer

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
) -> Trainer:
    """A ``Trainer`` over ``project`` (created from the scenario's library when missing) in ``scenario``'s world.

    ``scenario`` defaults to the one the project was made for, else
    ``servo``. ``agents`` > 1 runs that many independent copies of the
    scenario's world side by side (one robot trained, the others free to
    run what they are given); lessons are then taught in the scenario's world
    rather than in their own. ``hierarchy`` is the option of a scenario that
    takes one (swarm-forage's configuration, L1..L4; the project remembers it).
    """
    if agents < 1:
        raise HitabError(f"--agents must be at least 1. Got {agents}.")
    path = Path(project) if project is not None else None
    stored = stored_hierarchy = None
    if path is not None and path.exists():
        with Project.open(path, readonly=True) as p:
            stored = p.meta("scenario")
            stored_hierarchy = p.meta("hierarchy")
    if stored_hierarchy is not None and hierarchy is not None and stored_hierarchy != hierarchy:
        raise HitabError(f"{path} was made for hierarchy {stored_hierarchy!r}, not {hierarchy!r}; "
                         "leave out --hierarchy or open another project")
    hierarchy = hierarchy or stored_hierarchy
    name = scenario or stored or DEFAULT_SCENARIO
    sc = get_scenario(name, **({"hierarchy": hierarchy} if hierarchy is not None else {}))
    if stored is not None and scenario is not None and stored != scenario:
        raise HitabError(f"{path} was made for scenario {stored!r}, not {scenario!r}; "
                         f"leave out --scenario or open another project")
    if path is None:
        path = default_project_path(name, folder)

    def make(s: int) -> World:
        return sc.render_world(s, copies=agents)  # an environment draws the page's picture itself

    world = make(seed)
    proj = Project.open(path)
    try:
        if proj.meta("scenario") is None:
            proj.set_meta("scenario", name)
        if hierarchy is not None and proj.meta("hierarchy") is None:
            proj.set_meta("hierarchy", hierarchy)
        session = Session(proj, world, basics=sc.library(), seed=seed)
        sc.prepare_session(session)
    except BaseException:
        proj.close()
        raise
    return Trainer(
        session, scenario=sc, tps=tps, max_fps=max_fps, seed=seed, project_path=str(path.resolve()),
        make_world=make, lesson_worlds=agents == 1,
    )
