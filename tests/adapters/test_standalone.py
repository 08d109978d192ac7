"""``hitab export --python``: the exported module decides exactly as hitab's runtime does."""

from __future__ import annotations

import ast
import subprocess
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hitab.model as m
from hitab.adapters.bindings import parse_use
from hitab.adapters.standalone import export_python
from hitab.errors import DefinitionError
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios import scenario
from hitab.store import Project
from hitab.teach import Session
from hitab.teach.demonstrator import Demonstrator


def _load(text: str) -> Any:
    mod = types.ModuleType("exported")
    exec(compile(text, "exported", "exec"), mod.__dict__)
    return mod


def _readings(lib: Library, world: World, keys: list[str]) -> dict[str, float]:
    out = {}
    for k in keys:
        name = k.split("(", 1)[0]
        f = lib.feature(name)
        args = parse_use(k, f.parameters)
        fn = f.compute
        v = fn(world, np.array([0]), args) if fn is not None else world.compute(name, np.array([0]), args)
        out[k] = float(np.asarray(v)[0])
    return out


def _same_run(lib: Library, mod: Any, world: World, behaviour: str, bindings: dict[str, str], ticks: int) -> int:
    """Run the runtime and the exported controller side by side; the stacks agree at every tick."""
    rt = Runtime(lib, world, behaviour=behaviour, bindings=bindings)
    ctl = mod.Controller()
    changes = 0
    for t in range(ticks):
        deepest = len(rt.stack(0)) - 1
        flag = {0: None, 1: "done", 2: "failed"}[int(rt.raised[deepest, 0])]
        before = ctl.stack()
        name, _ = ctl.step(_readings(lib, world, mod.FEATURES), flag)
        rt.step()
        assert ctl.stack() == rt.stack(0), f"tick {t}: exported {ctl.stack()}, runtime {rt.stack(0)}"
        top = {0: None, 1: "done", 2: "failed"}[int(rt.root_raised[0])]
        assert ctl.top_raised == top, f"tick {t}"
        changes += ctl.stack() != before
        leaf = lib.hfa(rt.stack(0)[-1][0]).state(rt.stack(0)[-1][1])
        if name is not None:
            assert name == leaf.behaviour
    return changes


@pytest.fixture(scope="module")
def servo_library(tmp_path_factory: pytest.TempPathFactory) -> Library:
    sc = scenario("servo")
    s = Session(Project.open(tmp_path_factory.mktemp("servo") / "servo.hitab"), sc.make_world(0), basics=sc.library())
    Demonstrator(sc, seed=0).teach(s)
    lib = s.library
    s.close()
    return lib


def test_exported_servo_makes_the_runtimes_decisions(servo_library: Library) -> None:
    text = export_python(servo_library, "servo")
    mod = _load(text)
    assert mod.FEATURES == ["visible(ball)"]
    assert sorted(n for n, _ in mod.BEHAVIOURS) == ["goto", "stop", "turn_left"]
    sc = scenario("servo")
    ticks = changes = 0
    for seed in range(8):
        changes += _same_run(servo_library, mod, sc.make_world(100 + seed), "servo", {}, 400)
        ticks += 400
    assert ticks >= 3000 and changes >= 16  # every level moved, episode after episode


def _line_session(tmp: Path) -> Session:
    """An HFA learned on every feature kind: continuous, categorical, toroidal and boolean."""
    world = m.LineWorld(1, start=[5.0])
    s = Session(Project.open(tmp / "line.hitab"), world, basics="line")
    s.new_hfa("pace", [m.State("left", "left"), m.State("right", "right"), m.State("home", "goto", {"T": "a"})],
              [m.FeatureUse("position"), m.FeatureUse("side_of", {"T": "b"}), m.FeatureUse("clock"),
               m.FeatureUse("at", {"T": "a"})])
    rng = np.random.default_rng(4)

    def want(state: str, f: dict[str, float]) -> str:
        if f["clock"] in (6.0, 7.0) or f["side_of(b)"] == 1:
            return "home"
        if f["side_of(b)"] == 0 or f["at(a)"] == 1:
            return "left" if f["side_of(b)"] == 0 else "right"
        if f["position"] <= 2:
            return "right"
        return "right" if state in ("start", "home") else state

    for ep in range(6):
        s.reset(seed=ep)
        for _ in range(40):
            w = want(s.state(), s.runtime.features(0))
            if w != s.state():
                s.choose(w)
            if rng.random() < 0.1:
                s.choose(str(rng.choice(["left", "right", "home"])))  # noise: the trees get a few leaves
            s.step()
    s.testing()
    s.save("pace")
    return s


def test_exported_trees_agree_on_every_feature_kind_and_unknown_values(tmp_path: Path) -> None:
    s = _line_session(tmp_path)
    lib = s.library
    mod = _load(export_python(lib, "pace"))
    # Thousands of ticks in the world, and thousands of random readings, some unknown or never seen.
    _same_run(lib, mod, m.LineWorld(1), "pace", {}, 3000)
    h = lib.hfa("pace")
    cols = [fu.column(lib.feature(fu.feature).parameters) for fu in h.features]
    rng = np.random.default_rng(0)
    n = 3000
    X = np.column_stack([rng.uniform(-1, 11, n), rng.integers(0, 4, n).astype(float), rng.uniform(-9, 17, n),
                         rng.integers(0, 2, n).astype(float)])
    X[rng.random(X.shape) < 0.1] = np.nan
    node = mod.NODES[0]
    learned = 0
    for i, st in enumerate(h.state_names):
        fn = h.transitions.get(st)
        if fn is None or node["decide"][i] is None:
            continue
        learned += 1
        want = fn.compile(cols, h.state_names, hfa="pace", state=st)(X)
        got = [node["decide"][i](dict(zip(node["columns"], row, strict=True))) for row in X.tolist()]
        assert got == want.tolist(), st
    assert learned >= 3
    # Another learner's function is not plain code: refused, naming it.
    s.set_classifier("knn", "pace")
    s.learn("pace", force=True)
    with pytest.raises(DefinitionError, match=r"\(knn\) cannot be written as plain code"):
        export_python(s.library, "pace")
    s.close()


def test_module_needs_only_numpy_and_the_cli_writes_it(
    servo_library: Library, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hitab.model.jsonfmt import hfa_to_json

    proj = tmp_path / "servo.hitab"
    with Project.open(proj) as p:
        p.set_meta("basics", "arena")
        for name in servo_library.order():
            p.put_definition(name, hfa_to_json(servo_library.hfa(name)))
    out = tmp_path / "robot" / "servo_ctl.py"
    out.parent.mkdir()
    from hitab.cli import main

    assert main(["export", "--python", str(proj), "servo", "-o", str(out)]) == 0
    assert "servo as plain Python (NumPy only)" in capsys.readouterr().out
    assert main(["export", str(proj), "x.json", "--bind", "T=ball"]) == 1
    assert "--bind and -o go with --python" in capsys.readouterr().err
    tree = ast.parse(out.read_text())
    imported = {a.name for node in ast.walk(tree) if isinstance(node, ast.Import) for a in node.names}
    assert imported == {"numpy"} and not any(isinstance(node, ast.ImportFrom) for node in ast.walk(tree))
    # A robot without hitab: run it in a fresh interpreter that cannot import hitab.
    code = ("import sys; sys.modules['hitab'] = None\n"
            "import servo_ctl as c\nctl = c.Controller()\n"
            "print(ctl.step({'visible(ball)': 0.0}), ctl.step({'visible(ball)': 1.0}), ctl.stack())")
    r = subprocess.run([sys.executable, "-c", code], cwd=out.parent, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "('goto', {'T': 'ball'})" in r.stdout and "('approach_ball', 'approach')" in r.stdout


def test_what_cannot_be_exported_is_refused(servo_library: Library) -> None:
    with pytest.raises(DefinitionError, match="not an HFA of the library"):
        export_python(servo_library, "goto")
    fetch = m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"],
                  parameters=("T",), transitions={"start": m.Rules([], otherwise="go"),
                                                  "go": m.Rules([("done", "done")])})
    lib = m.basics("line")
    lib.add(fetch)
    with pytest.raises(DefinitionError, match=r"parameters \['T'\] must be bound to targets"):
        export_python(lib, "fetch")
    mod = _load(export_python(lib, "fetch", {"T": "b"}))
    assert mod.BEHAVIOURS == [("goto", {"T": "b"})]
    _same_run(lib, mod, m.LineWorld(1, start=[1.0]), "fetch", {"T": "b"}, 50)
