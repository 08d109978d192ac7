"""hitab.team's public names are pinned, and team imports only model (DESIGN.md, Shape of the code)."""

from __future__ import annotations

import ast
from pathlib import Path

import hitab.team


def test_team_exports() -> None:
    assert sorted(hitab.team.__all__) == sorted([
        "Command", "CoordinatorWorld", "Team", "TeamBehaviour", "TeamFeature", "TeamLibrary", "all_done", "all_of",
        "any_done", "any_failed", "any_of", "behaviour_level", "count", "count_done", "fraction", "global_feature",
        "in_behaviour", "in_state", "max_of", "mean", "min_of", "size", "sum_of", "team_feature",
    ])
    for name in hitab.team.__all__:
        assert hasattr(hitab.team, name), name


def test_team_imports_only_model() -> None:
    for f in Path(hitab.team.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("hitab."):
                assert node.module.startswith(("hitab.model", "hitab.errors", "hitab.team")), f"{f.name}: {node.module}"
