"""Demonstration datasets: a project's recorded episodes as Minari datasets, Parquet or CSV, and back.

What the demonstrator showed, tick by tick (``Session.record_episodes``),
leaves hitab in the formats behaviour-cloning baselines read:

* ``export_minari(project, "hitab/climb-v0")``: a Minari dataset (its own
  loader, ``minari.load_dataset``, opens it): observations are the HFA's
  feature rows (one more than the steps: the last is what it observed when
  the episode ended), actions the chosen state's index in ``state_names``
  (a ``Discrete`` space), rewards 0, every episode ``truncated`` at its end
  (a demonstration stops; the task does not say it ended), and each step's
  ``tick`` and whether the demonstrator chose (``demonstrated``) as infos;
* ``export_table(project, "climb.parquet")`` (or ``.csv``): one row per tick:
  ``episode, hfa, agent, level, seed, tick, mode, state, action`` and one column
  per feature, plus one ``final`` row per episode (``state`` empty).

``import_minari`` and ``import_table`` read them back into a project as
recorded episodes (source ``imported:...``), ready for ``Session.replay``.
Reading a file never runs code from it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hitab.adapters.bindings import need
from hitab.errors import HitabError
from hitab.model.examples import Mode
from hitab.store.project import EpisodeRecord, Project

__all__ = ["TABLE_COLUMNS", "export_minari", "export_table", "import_minari", "import_table"]

TABLE_COLUMNS = ("episode", "hfa", "agent", "level", "seed", "tick", "mode", "state", "action")
"""The columns every exported table starts with; the features follow, one column each."""


def _records(project: Project, hfa: str | None) -> list[EpisodeRecord]:
    ids = project.episode_ids(hfa)
    recs = [project.recorded_episode(i) for i in ids]
    if not recs:
        raise HitabError(f"{project.path}: no recorded episodes{'' if hfa is None else f' of {hfa!r}'}; "
                         "record some with Session.record_episodes()")
    shapes = {(r.hfa, r.columns, r.state_names) for r in recs}
    if len(shapes) > 1:
        names = sorted({r.hfa for r in recs})
        raise HitabError(f"{project.path}: the recorded episodes are of several HFAs or feature sets ({names}); "
                         "export one HFA at a time (hfa=...)")
    return recs


def export_table(project: Project, path: str | Path, *, hfa: str | None = None) -> Path:
    """Every recorded tick of ``hfa`` (default: the only HFA recorded) as Parquet (``.parquet``) or CSV."""
    out = Path(path)
    recs = _records(project, hfa)
    cols = list(recs[0].columns)
    rows: dict[str, list[Any]] = {c: [] for c in (*TABLE_COLUMNS, *cols)}
    for r in recs:
        actions = r.actions
        for i in range(len(r) + 1):
            last = i == len(r)
            rows["episode"].append(r.id)
            rows["hfa"].append(r.hfa)
            rows["agent"].append(r.agent)
            rows["level"].append(r.level)
            rows["seed"].append(r.seed)
            rows["tick"].append(int(r.ticks[-1]) + 1 if last and len(r) else int(r.ticks[i]) if not last else 0)
            rows["mode"].append("final" if last else r.modes[i])
            rows["state"].append("" if last else r.states[i])
            rows["action"].append(-1 if last else int(actions[i]))
            values = r.final if last else r.features[i]
            for c, v in zip(cols, values, strict=True):
                rows[c].append(float(v))
    meta = {"hitab": json.dumps({"hfa": recs[0].hfa, "states": list(recs[0].state_names), "columns": cols})}
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        if out.suffix == ".parquet":
            pa = need("pyarrow")
            pq = need("pyarrow.parquet")
            table = pa.table(rows).replace_schema_metadata(meta)
            pq.write_table(table, tmp)
        elif out.suffix == ".csv":
            with open(tmp, "w", newline="", encoding="utf-8") as f:
                w = csv.writer(f, lineterminator="\n")
                w.writerow(["#hitab", meta["hitab"]])
                w.writerow(list(rows))
                for k in range(len(rows["episode"])):
                    w.writerow(["" if (isinstance(v := rows[c][k], float) and math.isnan(v)) or v is None else v
                                for c in rows])
        else:
            raise HitabError(f"{out}: a table is written as .parquet or .csv, not {out.suffix or 'no suffix'!r}")
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def export_minari(project: Project, dataset_id: str, *, hfa: str | None = None, description: str = "") -> Any:
    """The recorded episodes of ``hfa`` as the Minari dataset ``dataset_id``; the ``MinariDataset``.

    It is written where Minari keeps datasets (``MINARI_DATASETS_PATH``, by
    default ``~/.minari/datasets``) in Minari's Arrow format.
    """
    minari = need("minari")
    from gymnasium import spaces
    from minari.data_collector.episode_buffer import EpisodeBuffer

    recs = _records(project, hfa)
    n = len(recs[0].columns)
    buffers = []
    for k, r in enumerate(recs):
        obs = np.vstack([r.features, r.final[None, :]]).astype(np.float32)
        T = len(r)
        buffers.append(EpisodeBuffer(
            id=k, seed=r.seed, observations=obs, actions=r.actions,
            rewards=[0.0] * T, terminations=[False] * T, truncations=[False] * (T - 1) + [True],
            # Minari's Arrow storage reads back infos of at least two dimensions.
            infos={"tick": np.append(r.ticks, r.ticks[-1] + 1)[:, None],
                   "demonstrated": np.array([m == Mode.TRAINING for m in r.modes] + [False])[:, None]},
        ))
    about = {"hfa": recs[0].hfa, "states": list(recs[0].state_names), "columns": list(recs[0].columns),
             "project": str(project.path)}
    return minari.create_dataset_from_buffers(
        dataset_id, buffers,
        observation_space=spaces.Box(-np.inf, np.inf, (n,), np.float32),
        action_space=spaces.Discrete(len(recs[0].state_names)),
        algorithm_name="hitab demonstrator",
        description=(description or f"Demonstrations of the hitab HFA {recs[0].hfa!r}, every tick.")
        + "\n\nhitab: " + json.dumps(about),
        data_format="arrow",
    )


def _import(project: Project, episodes: Sequence[dict[str, Any]], states: Sequence[str], columns: Sequence[str],
            source: str) -> list[int]:
    ids = []
    with project.transaction(f"import {len(episodes)} episode(s) from {source}"):
        for ep in episodes:
            i = project.begin_episode(ep["hfa"], columns=columns, states=states, agent=ep.get("agent", 0),
                                      level=ep.get("level", 0), episode=ep.get("episode", 0), seed=ep.get("seed"),
                                      source=f"imported:{source}")
            project.add_ticks(i, ep["ticks"])
            project.end_episode(i, ep.get("final"))
            ids.append(i)
    return ids


def _about(text: str, where: str) -> dict[str, Any]:
    marker = "hitab: "
    if marker not in text:
        raise HitabError(f"{where}: not a hitab demonstration dataset (its description names no HFA, states "
                         "and feature columns)")
    try:
        doc = json.loads(text[text.rindex(marker) + len(marker):])
    except ValueError as e:
        raise HitabError(f"{where}: the hitab description is not JSON ({e})") from None
    if not (isinstance(doc, dict) and isinstance(doc.get("hfa"), str) and isinstance(doc.get("states"), list)
            and isinstance(doc.get("columns"), list)):
        raise HitabError(f"{where}: the hitab description needs 'hfa', 'states' and 'columns'")
    return doc


def import_minari(project: Project, dataset_id: str) -> list[int]:
    """Read a Minari dataset written by ``export_minari`` back as recorded episodes; their ids."""
    minari = need("minari")
    ds = minari.load_dataset(dataset_id)
    doc = _about(str(ds.storage.metadata.get("description") or ""), f"Minari dataset {dataset_id!r}")
    states, cols = doc["states"], doc["columns"]
    episodes = []
    for ep in ds.iterate_episodes():
        obs = np.asarray(ep.observations, dtype=float)
        acts = np.asarray(ep.actions, dtype=np.int64).reshape(-1)
        if obs.shape != (len(acts) + 1, len(cols)):
            raise HitabError(f"Minari dataset {dataset_id!r}, episode {ep.id}: observations of shape {obs.shape}, "
                             f"expected ({len(acts) + 1}, {len(cols)})")
        if acts.size and (acts.min() < 0 or acts.max() >= len(states)):
            raise HitabError(f"Minari dataset {dataset_id!r}, episode {ep.id}: actions must index the {len(states)} states")
        infos = ep.infos or {}
        ticks = np.asarray(infos.get("tick", np.arange(len(acts) + 1)[:, None])).reshape(-1)
        shown = np.asarray(infos.get("demonstrated", np.ones((len(acts) + 1, 1), bool))).reshape(-1)
        episodes.append({
            "hfa": doc["hfa"], "episode": int(ep.id),
            "ticks": [(int(ticks[t]), (Mode.TRAINING if shown[t] else Mode.TESTING).value, states[int(acts[t])],
                       obs[t].tolist())
                      for t in range(len(acts))],
            "final": obs[-1].tolist(),
        })
    return _import(project, episodes, states, cols, f"minari:{dataset_id}")


def import_table(project: Project, path: str | Path) -> list[int]:
    """Read a table written by ``export_table`` (Parquet or CSV) back as recorded episodes; their ids."""
    p = Path(path)
    if not p.exists():
        raise HitabError(f"{p}: does not exist")
    if p.suffix == ".parquet":
        pq = need("pyarrow.parquet")
        try:
            table = pq.read_table(p)
        except Exception as e:  # pyarrow's errors have no common base worth naming
            raise HitabError(f"{p}: not a readable Parquet file ({e})") from None
        meta = (table.schema.metadata or {}).get(b"hitab")
        if meta is None:
            raise HitabError(f"{p}: not a hitab demonstration table (no 'hitab' metadata)")
        doc = _about("hitab: " + meta.decode("utf-8", "replace"), str(p))
        data = table.to_pydict()
    elif p.suffix == ".csv":
        with open(p, newline="", encoding="utf-8") as f:
            r = csv.reader(f)
            head = next(r, None)
            if not head or head[0] != "#hitab" or len(head) != 2:
                raise HitabError(f"{p}: line 1 must be the '#hitab' line export_table writes")
            doc = _about("hitab: " + head[1], str(p))
            names = next(r, None) or []
            data = {c: [] for c in names}
            for k, row in enumerate(r, start=3):
                if len(row) != len(names):
                    raise HitabError(f"{p}, line {k}: {len(row)} fields, expected {len(names)}")
                for c, v in zip(names, row, strict=True):
                    data[c].append(v)
    else:
        raise HitabError(f"{p}: a table is read from .parquet or .csv, not {p.suffix or 'no suffix'!r}")
    states, cols = doc["states"], doc["columns"]
    missing = [c for c in (*TABLE_COLUMNS, *cols) if c not in data]
    if missing:
        raise HitabError(f"{p}: columns {missing} are missing")

    def num(v: Any, what: str, k: int) -> float:
        if v in ("", None):
            return math.nan
        try:
            return float(v)
        except (TypeError, ValueError):
            raise HitabError(f"{p}, row {k + 1}: {what} must be a number, got {v!r}") from None

    by_ep: dict[str, dict[str, Any]] = {}
    for k in range(len(data["episode"])):
        key = str(data["episode"][k])
        ep = by_ep.setdefault(key, {"hfa": str(data["hfa"][k]), "agent": int(num(data["agent"][k], "agent", k)),
                                  "level": int(num(data["level"][k], "level", k)),
                                  "seed": None if data["seed"][k] in ("", None) else int(num(data["seed"][k], "seed", k)),
                                  "ticks": [], "final": None})
        feats = [num(data[c][k], c, k) for c in cols]
        if str(data["mode"][k]) == "final":
            ep["final"] = feats
            continue
        state = str(data["state"][k])
        if state not in states:
            raise HitabError(f"{p}, row {k + 1}: state {state!r} is not one of {states}")
        ep["ticks"].append((int(num(data["tick"][k], "tick", k)), str(data["mode"][k]), state, feats))
    return _import(project, list(by_ep.values()), states, cols, p.name)
