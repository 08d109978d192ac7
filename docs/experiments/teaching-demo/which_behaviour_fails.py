import sys, tempfile
from pathlib import Path
from hitab.scenarios import scenario
from hitab.scenarios.base import with_policy, run_episodes
from hitab.teach.demonstrator import Demonstrator, ErrorModel
import hitab.teach.demonstrator as D
from hitab.teach.session import Session
from hitab.teach.projectlib import open_scenario_project
seed = int(sys.argv[1])
sc = scenario("harvest", "atomic")
session = Session(open_scenario_project(Path(tempfile.mkdtemp())/"p.hitab", sc), sc.make_world(seed), basics=sc.library(), seed=seed)
sc.prepare_session(session)
t = Demonstrator(sc, seed=seed, errors=ErrorModel.named("novice"), total_budget=1024)
orig = D.Demonstrator._as_it_is
def ai(self, session, lesson, result, start):
    out = orig(self, session, lesson, result, start)
    print("as_it_is", lesson.name, out, "round", result.rounds, "mistakes so far", result.mistakes, flush=True)
    return out
D.Demonstrator._as_it_is = ai
res = t.teach(session)
for r in res: print(r.hfa, r.examples, r.stopped, r.mistakes)
lib = session.library
print("learned forage:", run_episodes(sc, lib, "forage", episodes=20, first_seed=5000, batch=20).rate)
for les in sc.curriculum[:-1]:
    l2 = lib.copy(); l2.add(with_policy(les))
    print("with oracle", les.name, ":", run_episodes(sc, l2, "forage", episodes=20, first_seed=5000, batch=20).rate)
