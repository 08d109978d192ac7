"""Plugins by entry points: a distribution installed beside hitab adds a scenario and a classifier by name."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

PYPROJECT = """\
[build-system]
requires = ["setuptools>=77"]
build-backend = "setuptools.build_meta"

[project]
name = "hitab-tinyplug"
version = "0.1"

[project.entry-points."hitab.scenarios"]
tiny-line = "tinyplug:TinyLine"

[project.entry-points."hitab.classifiers"]
tiny = "tinyplug:TinyTree"

[project.entry-points."hitab.basics"]
tiny-line = "tinyplug:tiny_basics"
"""

MODULE = '''\
"""A plugin of hitab's: the line scenario with a shorter line, and C4.5 under another name."""

from hitab.learn import C45Classifier
from hitab.model.world import line_basics
from hitab.scenarios.line import LineScenario


def tiny_basics():
    lib = line_basics()
    lib.basics = "tiny-line"
    return lib


class TinyLine(LineScenario):
    name = "tiny-line"
    description = "The line scenario, from a plugin."

    def library(self):
        return tiny_basics()


class TinyTree(C45Classifier):
    name = "tiny"
'''

CHILD = """
import json
from hitab.learn import classifier_names, make_classifier
from hitab.model import basics
from hitab.scenarios import scenario, scenario_api_test, scenario_names
from hitab.teach.demo import run_demo

scenario_api_test("tiny-line")
report = run_demo("tiny-line", episodes=5, classifier="tiny")
print(json.dumps({
    "scenarios": scenario_names(), "classifiers": list(classifier_names()),
    "classifier": type(make_classifier("tiny")).__name__, "basics": basics("tiny-line").basics,
    "scenario": type(scenario("tiny-line")).__module__, "demo": [report["scenario"], report["classifier"]],
    "success_rate": report["success_rate"],
}))
"""


def test_a_plugin_distribution_adds_a_scenario_and_a_classifier_found_by_name(tmp_path: Path) -> None:
    src = tmp_path / "tinyplug"
    src.mkdir()
    (src / "pyproject.toml").write_text(PYPROJECT, encoding="utf-8")
    (src / "tinyplug.py").write_text(MODULE, encoding="utf-8")
    site = tmp_path / "site"
    # Installed for real (metadata and all) into a folder of its own, which the child puts on its path.
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site),
                        str(src)], capture_output=True, text=True, timeout=600, check=False)
    assert r.returncode == 0, r.stderr
    assert (site / "tinyplug.py").exists() and list(site.glob("hitab_tinyplug-0.1.dist-info/entry_points.txt"))

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    child = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=600,
                           check=False, cwd=tmp_path, env=env)
    assert child.returncode == 0, child.stderr
    got = json.loads(child.stdout.strip().splitlines()[-1])
    assert "tiny-line" in got["scenarios"] and {"line", "servo"} <= set(got["scenarios"])
    assert got["classifiers"][0] == "c45" and "tiny" in got["classifiers"]
    assert got["classifier"] == "TinyTree" and got["basics"] == "tiny-line" and got["scenario"] == "tinyplug"
    assert got["demo"] == ["tiny-line", "tiny"] and 0.0 <= got["success_rate"] <= 1.0

    # Without the plugin on the path, the names are unknown, and the message lists what is known.
    alone = subprocess.run([sys.executable, "-c", "from hitab.scenarios import scenario; scenario('tiny-line')"],
                           capture_output=True, text=True, timeout=300, check=False, cwd=tmp_path)
    assert alone.returncode != 0 and "unknown scenario 'tiny-line'; known" in alone.stderr


def test_a_plugin_that_does_not_import_is_named_with_its_error(tmp_path: Path) -> None:
    dist = tmp_path / "site" / "hitab_broken-0.1.dist-info"
    dist.mkdir(parents=True)
    # Metadata written by hand: what matters here is a declared entry point whose module is missing.
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hitab-broken\nVersion: 0.1\n", encoding="utf-8")
    (dist / "entry_points.txt").write_text("[hitab.scenarios]\nbroken = no_such_module_xyz:Thing\n",
                                           encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    code = textwrap.dedent('''
        from hitab.errors import WorldError
        from hitab.scenarios import scenario, scenario_names
        assert "broken" in scenario_names()
        try:
            scenario("broken")
        except WorldError as e:
            print(e)
        ''')
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=False,
                       cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    assert "'broken = no_such_module_xyz:Thing' of hitab-broken 0.1" in r.stdout
    assert "ModuleNotFoundError" in r.stdout
