"""Agent hierarchies: coordinators over agents or other coordinators, their features and their commands.

A ``Team`` puts the world's agents (level 0) under coordinators (levels 1
and up), one vectorised ``Runtime`` per level. A coordinator HFA reads team
features (``count``, ``fraction``, ``any_of``, ``mean``, ``in_state``,
``global_feature``, ...) and its states command its children: entering one
switches every child at once, per role in a heterogeneous team.
"""

from hitab.team.aggregates import (
    TeamFeature,
    all_done,
    all_of,
    any_done,
    any_failed,
    any_of,
    count,
    count_done,
    fraction,
    global_feature,
    in_behaviour,
    in_state,
    max_of,
    mean,
    min_of,
    size,
    sum_of,
    team_feature,
)
from hitab.team.command import Command, TeamBehaviour, TeamLibrary, behaviour_level
from hitab.team.hierarchy import CoordinatorWorld, Team

__all__ = [
    "Command",
    "CoordinatorWorld",
    "Team",
    "TeamBehaviour",
    "TeamFeature",
    "TeamLibrary",
    "all_done",
    "all_of",
    "any_done",
    "any_failed",
    "any_of",
    "behaviour_level",
    "count",
    "count_done",
    "fraction",
    "global_feature",
    "in_behaviour",
    "in_state",
    "max_of",
    "mean",
    "min_of",
    "size",
    "sum_of",
    "team_feature",
]
