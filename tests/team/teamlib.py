"""A small library for team tests on the reference world: agents shuttle, coordinators recall them."""

from __future__ import annotations

import hitab.model as m
import hitab.team as t


def line_library() -> m.Library:
    lib = m.basics("line")
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"],
                  parameters=("T",),
                  transitions={"start": m.Rules([], otherwise="go"), "go": m.Rules([("done", "done")])}))
    lib.add(m.HFA("shuttle", [m.State("to_a", "fetch", {"T": "a"}), m.State("to_b", "fetch", {"T": "b"})], ["done"],
                  transitions={"start": m.Rules([], otherwise="to_a"), "to_a": m.Rules([("done", "to_b")]),
                               "to_b": m.Rules([("done", "to_a")])}))
    lib.add_feature(t.any_of("any_at_b", "at", {"T": "b"}))
    lib.add_feature(t.all_of("all_home", "at", {"T": "home"}))
    lib.add(m.HFA("boss", [m.State("work", "shuttle"), m.State("recall", "fetch", {"T": "home"})],
                  ["any_at_b", "all_home"],
                  transitions={"start": m.Rules([], otherwise="work"), "work": m.Rules([("any_at_b", "recall")]),
                               "recall": m.Rules([("all_home", "work")])}))
    return lib


def show(team: t.Team, level: int, unit: int) -> str:
    return " / ".join(f"{b}:{s}" for b, s in team.stack(level, unit))
