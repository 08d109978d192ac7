"""Which of a taught BabyAI project's HFAs its failures come from: the task run as taught, then with each HFA of
the curriculum in turn run by its demonstrator instead (BabyAI's bot for the motions, the features' own rules for
the rest), on the same fresh episodes as `hitab demo`'s (seeds 1,000,000 + 1,000 x seed onward).

    python which_hfa_fails.py PROJECT.hitab SEED EPISODES
"""

import sys

from hitab.scenarios.base import evaluate, oracle_library
from hitab.store.project import Project
from hitab.teach.projectlib import project_library, project_scenario

path, seed, episodes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with Project.open(path, readonly=True) as p:
    record = project_scenario(p)
    assert record is not None, f"{path} does not say which scenario it was made for"
    sc = record.make()
    taught = project_library(p)
bot = oracle_library(sc, monolithic=False)
first = 1_000_000 + 1000 * seed
print(f"{sc.name}, seed {seed}, {episodes} fresh episodes")
print(f"  as taught: {evaluate(sc, taught, episodes=episodes, first_seed=first).rate:.3f}")
for les in sc.curriculum:
    lib = taught.copy()
    lib.add(bot.hfa(les.name))
    print(f"  {les.name} by its demonstrator: {evaluate(sc, lib, episodes=episodes, first_seed=first).rate:.3f}")
