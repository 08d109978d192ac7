"""The public surface is small and pinned: a name added or lost here is a decision, not an accident."""

from __future__ import annotations

import hitab
import hitab.model


def test_package_exports() -> None:
    assert sorted(hitab.__all__) == sorted([
        "HFA", "Behaviour", "DefinitionError", "Feature", "FeatureKind", "FeatureUse", "Flag", "HitabError",
        "Library", "LibraryFormatError", "NotFittedError", "Param", "Rules", "Runtime", "State", "StoreError",
        "Target", "World", "__version__", "load_library", "save_library",
    ])
    for name in hitab.__all__:
        assert hasattr(hitab, name), name


def test_model_exports() -> None:
    assert sorted(hitab.model.__all__) == sorted([
        "HFA", "Behaviour", "Context", "Event", "Example", "ExampleKind", "ExampleStatus", "Feature",
        "FeatureKind", "FeatureUse", "Flag", "FlagRaised", "Library", "LineWorld", "Param", "Rules", "Runtime",
        "State", "StateChanged", "Target", "TransitionFunction", "World", "basics", "library_from_json",
        "library_to_json", "load_library", "register_basics", "register_transition_kind", "save_library",
        "to_dot", "to_mermaid", "to_text", "world_api_test",
    ])
    for name in hitab.model.__all__:
        assert hasattr(hitab.model, name), name


def test_model_imports_nothing_else_of_hitab() -> None:
    import ast
    from pathlib import Path

    for f in Path(hitab.model.__file__).parent.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("hitab."):
                assert node.module.startswith(("hitab.model", "hitab.errors")), f"{f.name} imports {node.module}"


def test_learn_exports() -> None:
    import hitab.learn

    assert sorted(hitab.learn.__all__) == sorted([
        "C45", "FEATURE_KINDS", "C45Classifier", "C45NotFittedError", "ExampleCache", "HMMClassifier", "LearnReport",
        "LearnedTransition", "OC1", "OC1Classifier", "SklearnClassifier", "TransitionClassifier", "classifier_api_test", "classifier_from_json",
        "classifier_names", "column_kinds", "learn_state", "make_classifier", "register_classifier", "with_history",
    ])
    for name in hitab.learn.__all__:
        assert hasattr(hitab.learn, name), name


def test_experiments_exports_and_nothing_below_imports_them() -> None:
    import ast
    from pathlib import Path

    import hitab.experiments

    assert sorted(hitab.experiments.__all__) == sorted([
        "BACKENDS", "Experiment", "Options", "Outcome", "get", "names", "register", "render_report",
        "run_experiment",
    ])
    for name in hitab.experiments.__all__:
        assert hasattr(hitab.experiments, name), name
    root = Path(hitab.__file__).parent
    for f in root.rglob("*.py"):
        if f.parent.name == "experiments" or f.parent == root / "cli":
            continue
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                assert not node.module.startswith("hitab.experiments"), f"{f} imports {node.module}"


def test_scenarios_exports() -> None:
    import hitab.scenarios

    assert sorted(hitab.scenarios.__all__) == sorted([
        "Evaluation", "Lesson", "Policy", "PolicyTransition", "PolicyView", "RulePolicy", "Scenario", "Teachable",
        "TeamLesson", "evaluate", "oracle_library", "register_scenario", "register_scenario_source", "scenario",
        "scenario_api_test", "scenario_names",
    ])
    for name in hitab.scenarios.__all__:
        assert hasattr(hitab.scenarios, name), name


def test_the_old_paths_of_moved_modules_answer_for_one_release_with_a_warning() -> None:
    import subprocess
    import sys

    # A fresh interpreter: the old paths are answered on first import.
    code = """
import warnings
import hitab.scenarios as new
import hitab.scenarios.as_envs as as_envs
import hitab.scenarios.base as base
import hitab.scenarios.envs as envs
import hitab.scenarios.flat as flat
moved = []
for old, want in [("from hitab.world.scenarios import scenario, evaluate", new.scenario),
                  ("from hitab.world.scenarios.base import evaluate", base.evaluate),
                  ("from hitab.world.scenarios.flat import FLAT_RULE", flat.FLAT_RULE),
                  ("from hitab.world.scenarios.patrol_swarm import TeamLesson", base.TeamLesson),
                  ("from hitab.adapters.scenarios import SpreadScenario", envs.SpreadScenario),
                  ("from hitab.adapters.envs import ScenarioEnv", as_envs.ScenarioEnv),
                  ("from hitab.adapters import ScenarioEnv, mountain_car", as_envs.ScenarioEnv)]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scope = {}
        exec(old, scope)
    name = old.split("import ")[1].split(",")[0]
    assert scope[name] is want, old
    assert any(issubclass(w.category, DeprecationWarning) and "moved to hitab.scenarios" in str(w.message)
               and "next release" in str(w.message) for w in caught), (old, [str(w.message) for w in caught])
    moved.append(old)
import hitab.world.scenarios.base
assert hitab.world.scenarios.base is base and hitab.world.scenarios is new
try:
    from hitab.adapters import NoSuchName
except ImportError as e:
    assert "NoSuchName" in str(e)
else:
    raise AssertionError("an unknown name of hitab.adapters must still be an ImportError")
print(len(moved))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "7"
