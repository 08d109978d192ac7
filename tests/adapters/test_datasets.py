"""Demonstration datasets: whole episodes recorded, exported to Minari, Parquet and CSV, imported, replayed."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import numpy as np
import pytest

from hitab.adapters.datasets import export_minari, export_table, import_minari, import_table
from hitab.errors import HitabError
from hitab.scenarios import scenario
from hitab.scenarios.base import evaluate
from hitab.store import Project
from hitab.teach import Session
from hitab.teach.demonstrator import CLASSIC, Demonstrator


@pytest.fixture(scope="module")
def taught(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """MountainCar's climb taught by the demonstrator with every tick recorded."""
    path = tmp_path_factory.mktemp("car") / "car.hitab"
    sc = scenario("gymnasium:MountainCar-v0")
    s = Session(Project.open(path), sc.make_world(0), basics=sc.library())
    s.record_episodes()
    Demonstrator(sc, seed=0, **CLASSIC).teach(s)  # taught to the end: every disagreement corrected
    s.close()
    return path


def test_every_tick_of_every_episode_is_recorded(taught: Path) -> None:
    with Project.open(taught, readonly=True) as p:
        ids = p.episode_ids("climb")
        recs = [p.recorded_episode(i) for i in ids]
        examples = p.examples("climb")
    assert len(recs) >= 3
    assert sum(len(r) for r in recs) >= 400
    for r in recs:
        assert r.columns == ("position", "velocity") and r.state_names == ("start", "left", "right")
        assert np.array_equal(r.ticks, np.arange(len(r))) and r.ended is not None
        assert not np.isnan(r.final).any()
    # The demonstrated episodes hold the demonstrator's every choice: each demonstration is a change in them.
    shown = [r for r in recs if r.modes[0] == "training"]
    assert shown, "the demonstrator's training episodes were recorded"
    changes = sum(int((np.array(r.states[1:]) != np.array(r.states[:-1])).sum()) + (r.states[0] != "start")
                  for r in shown)
    demonstrated = [e for e in examples if e.kind.value == "demonstration"]
    assert changes == len(demonstrated)
    # Pushing the way the car moves: every training tick's choice agrees with the sign of the velocity seen.
    for r in shown:
        v = r.features[:, 1]
        for st, vel in zip(r.states, v, strict=True):
            if st != "start":
                assert (st == "left") == (vel < 0)
    db = sqlite3.connect(taught)
    with pytest.raises(sqlite3.IntegrityError, match="never deletes recorded ticks"):
        db.execute("DELETE FROM episode_ticks")
    with pytest.raises(sqlite3.IntegrityError, match="never rewrites recorded ticks"):
        db.execute("UPDATE episode_ticks SET state = 'left'")
    db.close()


def test_minari_loader_opens_the_export_and_it_comes_back(taught: Path, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    with Project.open(taught, readonly=True) as p:
        recs = [p.recorded_episode(i) for i in p.episode_ids()]
        export_minari(p, "hitab/climb-v0")
    ds = minari.load_dataset("hitab/climb-v0")  # Minari's own loader
    assert ds.total_episodes == len(recs) and ds.total_steps == sum(len(r) for r in recs)
    assert ds.action_space.n == 3 and ds.observation_space.shape == (2,)
    for ep, r in zip(ds.iterate_episodes(), recs, strict=True):
        assert np.allclose(ep.observations[:-1], r.features.astype(np.float32))
        assert np.array_equal(ep.actions, r.actions) and bool(ep.truncations[-1])
    # Back into another project, tick for tick.
    with Project.open(tmp_path / "other.hitab") as q:
        ids = import_minari(q, "hitab/climb-v0")
        back = [q.recorded_episode(i) for i in ids]
    assert [b.states for b in back] == [r.states for r in recs]
    assert all(b.source == "imported:minari:hitab/climb-v0" for b in back)
    assert all(np.allclose(b.features, r.features.astype(np.float32)) for b, r in zip(back, recs, strict=True))


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_tables_round_trip_and_replay_teaches_a_fresh_project(taught: Path, tmp_path: Path, suffix: str) -> None:
    out = tmp_path / f"climb{suffix}"
    with Project.open(taught, readonly=True) as p:
        recs = [p.recorded_episode(i) for i in p.episode_ids()]
        export_table(p, out)
    if suffix == ".parquet":
        import pyarrow.parquet as pq

        t = pq.read_table(out)
        assert t.num_rows == sum(len(r) + 1 for r in recs)
        assert t.column_names[:9] == ["episode", "hfa", "agent", "level", "seed", "tick", "mode", "state", "action"]
    sc = scenario("gymnasium:MountainCar-v0")
    s = Session(Project.open(tmp_path / f"fresh{suffix}.hitab"), sc.make_world(0), basics=sc.library())
    ids = import_table(s.project, out)
    back = [s.project.recorded_episode(i) for i in ids]
    assert [b.states for b in back] == [r.states for r in recs]
    assert all(np.allclose(b.features, r.features) and np.allclose(b.final, r.final) for b, r in zip(back, recs, strict=True))
    # Replay every recorded episode (the demonstrated ones and the watched tests), then learn: the climb
    # learned from the dataset alone reaches the flag too.
    s.new_hfa("climb", list(sc.lesson("climb").hfa.states), list(sc.lesson("climb").hfa.features))
    for b in back:
        s.replay(b)
    s.testing()
    ev = evaluate(sc, s.library, lesson="climb", episodes=30, first_seed=2_000_000)
    assert ev.rate >= 0.9, (ev, s.describe("left"), s.describe("right"))
    s.close()


def test_bad_tables_are_refused_by_name(tmp_path: Path) -> None:
    bad = tmp_path / "x.csv"
    bad.write_text("episode,hfa\n1,climb\n")
    with Project.open(tmp_path / "p.hitab") as p:
        with pytest.raises(HitabError, match=r"x.csv: line 1 must be the '#hitab' line"):
            import_table(p, bad)
        bad.write_text('#hitab,"{""hfa"": ""h"", ""states"": [""start"", ""a""], ""columns"": [""x""]}"\n'
                       "episode,hfa,agent,level,seed,tick,mode,state,action,x\n1,h,0,0,,0,training,b,1,0.5\n")
        with pytest.raises(HitabError, match=r"row 1: state 'b' is not one of \['start', 'a'\]"):
            import_table(p, bad)
        with pytest.raises(HitabError, match="no recorded episodes"):
            export_table(p, tmp_path / "y.parquet")
        txt = bad.with_suffix(".txt")
        txt.write_text("")
        with pytest.raises(HitabError, match=r"read from .parquet or .csv, not ..txt"):
            import_table(p, txt)
