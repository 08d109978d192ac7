"""``hitab demo``: a scenario's curriculum taught by its scripted demonstrator, then evaluated."""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hitab.errors import HitabError
from hitab.learn.classifiers import DEFAULT_CLASSIFIER, ClassifierChoice
from hitab.teach.demonstrator import Demonstrator, LessonResult
from hitab.teach.projectlib import open_scenario_project
from hitab.teach.session import Session

__all__ = ["run_demo"]


def run_demo(
    scenario_name: str,
    *,
    seed: int = 0,
    monolithic: bool = False,
    episodes: int = 100,
    project: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    on_episode: Callable[[int, bool], None] | None = None,
    curriculum: str = "basic",
    classifier: str = DEFAULT_CLASSIFIER.name,
    history: int = 0,
    **demonstrator: Any,
) -> dict[str, Any]:
    """Teach ``scenario_name`` through a Session, evaluate ``episodes`` fresh episodes; a JSON-able report.

    ``classifier`` learns every state; ``history`` past ticks are recorded with each example
    (a classifier that reads history records what it needs anyway).
    """
    from hitab.scenarios import scenario as get_scenario
    from hitab.scenarios.base import evaluate

    choice = ClassifierChoice(classifier)  # an unknown name is refused before a project is made
    sc = get_scenario(scenario_name, curriculum)
    if monolithic and sc.no_monolithic:
        raise HitabError(f"scenario {scenario_name!r} has no monolithic form: {sc.no_monolithic}")
    t0 = time.perf_counter()
    tmp = None
    if project is None:
        tmp = tempfile.TemporaryDirectory(prefix="hitab-demo-")
        project = Path(tmp.name) / f"{scenario_name}.hitab"
    try:
        session = Session(open_scenario_project(project, sc), sc.make_world(seed), basics=sc.library(), seed=seed,
                          classifier=choice, history=history)
        sc.prepare_session(session)
        teacher = Demonstrator(sc, seed=seed, monolithic=monolithic, progress=progress, **demonstrator)
        lessons: list[LessonResult] = teacher.teach(session)
        taught = time.perf_counter() - t0
        top = teacher.lessons()[-1]
        if progress is not None:
            progress(f"evaluating {top.name} on {episodes} episodes")
        first = 1_000_000 + seed * 1000
        judged = None if progress is None else (lambda k: progress(f"{k}/{episodes} episodes judged"))
        if monolithic:
            result = evaluate(sc, session.library, lesson=top.name, episodes=episodes, first_seed=first,
                              progress=judged)
        else:  # the scenario judges its whole task (a team's runs its agents under their coordinators)
            result = sc.evaluate_library(session.library, episodes=episodes, first_seed=first, progress=judged)
        if on_episode is not None:
            for i, ok in enumerate(result.successes):
                on_episode(i, ok)
        report: dict[str, Any] = {
            "scenario": scenario_name,
            "seed": seed,
            "curriculum": curriculum,
            "monolithic": monolithic,
            "classifier": classifier,
            "behaviour": top.name,
            "success_rate": result.rate,
            "episodes": len(result.successes),
            "examples": sum(r.examples for r in lessons),
            "per_hfa": {r.hfa: r.as_dict() for r in lessons},
            "protocol": teacher.protocol(),
            "seconds": {"teaching": round(taught, 2), "evaluation": round(time.perf_counter() - t0 - taught, 2)},
        }
        # A team's lessons train different levels: what each level cost, together.
        level_of = {les.name: les.level for les in teacher.lessons()}
        if any(level_of.values()):
            per_level: dict[str, int] = {}
            for r in lessons:
                key = f"level {level_of.get(r.hfa, 0)}"
                per_level[key] = per_level.get(key, 0) + r.examples
            report["examples_per_level"] = per_level
        report.update(sc.demo_extra(session, seed=seed, episodes=episodes))
        session.close()
        return report
    finally:
        if tmp is not None:
            tmp.cleanup()


def format_report(r: dict[str, Any]) -> str:
    """The demo's report as a few readable lines."""
    cur = "" if r.get("curriculum", "basic") == "basic" else f", {r['curriculum']} curriculum"
    lines = [f"{r['scenario']} ({'monolithic' if r['monolithic'] else 'hierarchical'}{cur}, seed {r['seed']})"]
    width = max([len(n) for n in r["per_hfa"]] + [3])
    lines.append(f"  {'HFA':<{width}}  examples  demonstrated  corrections  in context  rounds  checks passed  stopped")
    for name, h in r["per_hfa"].items():
        stopped = h.get("stopped") or ("good-enough" if h["learned"] else "-")
        lines.append(
            f"  {name:<{width}}  {h['examples']:>8}  {h['demonstrations']:>12}  {h['corrections']:>11}"
            f"  {h.get('corrections_in_context', 0):>10}  {h['rounds']:>6}  {h.get('checks_passed', 0):>13}  {stopped}"
        )
    lines.append(f"  total examples: {r['examples']}")
    lines.append(
        f"  success rate: {r['success_rate']:.2f} over {r['episodes']} fresh episodes of {r['behaviour']}"
    )
    for k, v in r.items():
        if k.startswith(("without_", "compare")) or k == "examples_per_level":
            lines.append(f"  {k}: {v}")
    s = r["seconds"]
    lines.append(f"  time: {s['teaching']:.1f} s teaching, {s['evaluation']:.1f} s evaluating")
    return "\n".join(lines)
