"""Other people's environments as hitab worlds: Gymnasium envs and PettingZoo parallel envs.

Needs the adapters' extra: ``pip install 'hitab[envs]'``. The other way round,
hitab scenarios as environments, is ``hitab.scenarios.as_envs``; scenarios
over these worlds are ``hitab.scenarios.envs``.
"""

from hitab.adapters.bindings import need

need("gymnasium")
need("pettingzoo")

from hitab.adapters.worlds import (  # noqa: E402
    KNOWN,
    Action,
    EnvWorld,
    GymWorld,
    Observed,
    ParallelWorld,
    make_env_world,
)

__all__ = [
    "KNOWN",
    "Action",
    "EnvWorld",
    "GymWorld",
    "Observed",
    "ParallelWorld",
    "make_env_world",
]
