"""How well goto's features say what BabyAI's bot does, and what the features' own rules achieve alone.

For each level: BabyAI's bot plays EPISODES episodes (world seed 7); at every tick where it moves (left, right,
forward, toggle) toward a go-to step, is its move the one goto's rules (``_by_features``) choose from
``facing(T)``, ``way(T)``, ``front_closed`` and ``explore_way`` of that step's target? Then the task run by the
features' own rules (the oracle, no bot) on EPISODES fresh episodes (seeds 4,242 onward).

    python bot_agreement.py EPISODES
"""

import sys

import numpy as np

from hitab.adapters.babyai import ACTIONS, BabyAIWorld
from hitab.scenarios import scenario
from hitab.scenarios.babyai import GOTO_FEATURES, VERBS, _by_features
from hitab.scenarios.base import evaluate

episodes = int(sys.argv[1])
index = {a.name: float(a.action) for a in ACTIONS}  # type: ignore[arg-type]
for level in ("GoToLocal", "GoToSeqS5R2", "GoToSeq"):
    w = BabyAIWorld(level, copies=episodes, verbs=VERBS.get(level))
    w.reset(7)
    agree = moves = 0
    for _ in range(int(w.episode_limit or 100)):
        live = np.flatnonzero(~w.episode_over)
        if not live.size:
            break
        acts = {int(c): w.bot_action(int(c)) for c in live}
        for c, act in acts.items():
            k = int(w.compute("steps_done", np.array([c]), {})[0])
            if act not in ("left", "right", "forward", "toggle") or k >= len(w.missions[c].steps):
                continue
            t = "mission(T)" if k == 0 else f"mission{k + 1}(T)"
            f = {fu.column(w.library().feature(fu.feature).parameters): float(
                w.compute(fu.feature, np.array([c]), {"T": t} if fu.bindings else {})[0]) for fu in GOTO_FEATURES}
            moves += 1
            agree += _by_features("goto", f, "T") == act
        rows = np.full((w.n_agents, 1), index["wait"])
        for c, act in acts.items():
            rows[c, 0] = index[act]
        w.apply(rows)
    oracle = evaluate(scenario(f"gymnasium:BabyAI-{level}-v0"), episodes=episodes, first_seed=4242, batch=episodes)
    print(f"{level}: the bot's move is goto's rule's on {agree} of {moves} ticks ({agree / moves:.3f}); "
          f"bot success {w.succeeded.mean():.3f}; the features' own rules succeed in {oracle.rate:.3f} "
          f"of {episodes} episodes")
