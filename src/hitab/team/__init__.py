"""Agent hierarchies: coordinators over agents or other coordinators, their features and their commands.

A ``Team`` puts the world's agents (level 0) under coordinators (levels 1
and up), one vectorised ``Runtime`` per level. A coordinator HFA reads team
features (``count``, ``fraction``, ``any_of``, ``mean``, ``in_state``,
``global_feature``, ...) and its states command its children: entering one
switches every child at once, per role in a heterogeneous team.
"""

from hitab.team import aggregates
from hitab.team.aggregates import *  # noqa: F403  (every team feature constructor is the package's)
from hitab.team.command import Command, TeamBehaviour, TeamLibrary, behaviour_level
from hitab.team.hierarchy import CoordinatorWorld, Team

__all__ = ["Command", "CoordinatorWorld", "Team", "TeamBehaviour", "TeamLibrary", "behaviour_level"]
__all__ += aggregates.__all__
__all__.remove("Where")  # a type alias of the constructors' arguments, not one of the team's names
