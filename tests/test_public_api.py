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
