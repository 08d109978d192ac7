-- A hitab project at schema version 3, as hitab 0.1.0 wrote it: a session on the
-- line world taught "bounce" with classifier="knn", "drift" after set_classifier("oc1"),
-- and "plain" with the default classifier. Dumped with sqlite3's iterdump, which
-- leaves out the two pragmas the file also had: application_id = 1214862402 (HiTB)
-- and user_version = 3 (tests/store/test_store_migration.py sets them).
BEGIN TRANSACTION;
CREATE TABLE definition_history (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL,
        version INTEGER NOT NULL,
        doc TEXT,
        saved REAL NOT NULL,
        UNIQUE (name, version)
    );
INSERT INTO "definition_history" VALUES(1,'bounce',1,'{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{}}',1.79753363257120347016e+09);
INSERT INTO "definition_history" VALUES(2,'bounce',2,'{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{"start":{"kind":"learned","columns":["position"],"states":["right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0]],"y":[0],"kinds":["continuous"],"periods":[null],"seed":0}}},"right":{"kind":"learned","columns":["position"],"states":["left","right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0],[9.0]],"y":[1,0],"kinds":["continuous"],"periods":[null],"seed":0}}}}}',1.79753363297183704379e+09);
INSERT INTO "definition_history" VALUES(3,'drift',1,'{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{}}',1.7975336329734508991e+09);
INSERT INTO "definition_history" VALUES(4,'drift',2,'{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{"start":{"kind":"learned","columns":["position"],"states":["left"],"classifier":{"classifier":"oc1","params":{},"model":{"format":"hitab.oc1","version":1,"params":{"impurity":"twoing","restarts":20,"jumps":5,"oblique":true,"prune_fraction":0.1,"se_rule":0.0,"random_state":0},"classes":[0],"n_features":1,"feature_kinds":["continuous"],"periods":[null],"encoding":{"scale":true,"center":[3.0],"spread":[1.0],"categories":[[]]},"tree":[{"counts":[1.0]}]}}}}}',1.79753363297942280766e+09);
INSERT INTO "definition_history" VALUES(5,'plain',1,'{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"}],"features":[{"feature":"position"}],"transitions":{}}',1.79753363298049426079e+09);
CREATE TABLE definitions (
        name TEXT PRIMARY KEY,
        doc TEXT NOT NULL,
        updated REAL NOT NULL
    , version INTEGER NOT NULL DEFAULT 1, deleted INTEGER NOT NULL DEFAULT 0);
INSERT INTO "definitions" VALUES('bounce','{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{"start":{"kind":"learned","columns":["position"],"states":["right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0]],"y":[0],"kinds":["continuous"],"periods":[null],"seed":0}}},"right":{"kind":"learned","columns":["position"],"states":["left","right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0],[9.0]],"y":[1,0],"kinds":["continuous"],"periods":[null],"seed":0}}}}}',1.79753363297183704379e+09,2,0);
INSERT INTO "definitions" VALUES('drift','{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"},{"name":"right","behaviour":"right"}],"features":[{"feature":"position"}],"transitions":{"start":{"kind":"learned","columns":["position"],"states":["left"],"classifier":{"classifier":"oc1","params":{},"model":{"format":"hitab.oc1","version":1,"params":{"impurity":"twoing","restarts":20,"jumps":5,"oblique":true,"prune_fraction":0.1,"se_rule":0.0,"random_state":0},"classes":[0],"n_features":1,"feature_kinds":["continuous"],"periods":[null],"encoding":{"scale":true,"center":[3.0],"spread":[1.0],"categories":[[]]},"tree":[{"counts":[1.0]}]}}}}}',1.79753363297942280766e+09,2,0);
INSERT INTO "definitions" VALUES('plain','{"parameters":[],"doc":"","states":[{"name":"start","behaviour":"start"},{"name":"left","behaviour":"left"}],"features":[{"feature":"position"}],"transitions":{}}',1.79753363298049426079e+09,1,0);
CREATE TABLE episode_ticks (
        episode INTEGER NOT NULL REFERENCES episodes (id),
        tick INTEGER NOT NULL,
        mode TEXT NOT NULL,
        state TEXT NOT NULL,
        features TEXT NOT NULL,
        PRIMARY KEY (episode, tick)
    );
CREATE TABLE episodes (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        hfa TEXT NOT NULL,
        agent INTEGER NOT NULL,
        level INTEGER NOT NULL,
        episode INTEGER NOT NULL,
        seed INTEGER,
        columns TEXT NOT NULL,
        states TEXT NOT NULL,
        source TEXT NOT NULL,
        started REAL NOT NULL,
        ended REAL,
        final TEXT
    );
CREATE TABLE examples (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        hfa TEXT NOT NULL,
        from_state TEXT NOT NULL,
        to_state TEXT NOT NULL,
        features TEXT NOT NULL,
        kind TEXT NOT NULL,
        agent INTEGER NOT NULL,
        tick INTEGER NOT NULL,
        episode INTEGER NOT NULL,
        pair INTEGER NOT NULL,
        created REAL NOT NULL,
        status TEXT NOT NULL
    , seq INTEGER NOT NULL DEFAULT 0);
INSERT INTO "examples" VALUES(1,'bounce','start','right','{"position":5.0}','demonstration',0,2,0,1,1.79753363294381046299e+09,'active',1);
INSERT INTO "examples" VALUES(2,'bounce','right','right','{"position":5.0}','default',0,2,0,1,1.79753363294381046299e+09,'active',1);
INSERT INTO "examples" VALUES(3,'bounce','right','left','{"position":9.0}','demonstration',0,6,0,2,1.79753363294723701474e+09,'active',2);
INSERT INTO "examples" VALUES(4,'bounce','left','left','{"position":9.0}','default',0,6,0,2,1.79753363294723701474e+09,'active',2);
INSERT INTO "examples" VALUES(5,'drift','start','left','{"position":3.0}','demonstration',0,12,0,3,1.79753363297568106646e+09,'active',3);
INSERT INTO "examples" VALUES(6,'drift','left','left','{"position":3.0}','default',0,12,0,3,1.79753363297568106646e+09,'active',3);
INSERT INTO "examples" VALUES(7,'plain','start','left','{"position":2.0}','demonstration',0,13,0,4,1.79753363298227119442e+09,'active',4);
INSERT INTO "examples" VALUES(8,'plain','left','left','{"position":2.0}','default',0,13,0,4,1.79753363298227119442e+09,'active',4);
CREATE TABLE learned (
        hfa TEXT NOT NULL,
        state TEXT NOT NULL,
        doc TEXT NOT NULL,
        examples_digest TEXT NOT NULL,
        updated REAL NOT NULL,
        PRIMARY KEY (hfa, state)
    );
INSERT INTO "learned" VALUES('bounce','start','{"kind":"learned","columns":["position"],"states":["right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0]],"y":[0],"kinds":["continuous"],"periods":[null],"seed":0}}}','knn:610c12fa5e91b683b03b4db8c28e7e092907824f1f3ded8675eae8f95a2aea56',1.79753363297183704379e+09);
INSERT INTO "learned" VALUES('bounce','left','{"kind":"stay"}','knn:bc55e356481736d0ab6a22be34d28090f7a63ab207b981c8e3778ef6b9548825',1.79753363297183704379e+09);
INSERT INTO "learned" VALUES('bounce','right','{"kind":"learned","columns":["position"],"states":["left","right"],"classifier":{"classifier":"knn","params":{},"model":{"X":[[5.0],[9.0]],"y":[1,0],"kinds":["continuous"],"periods":[null],"seed":0}}}','knn:09896ca447c19ddcc2f17b89e205cd46663e1a8e0f63a44271266137f9d937a7',1.79753363297183704379e+09);
INSERT INTO "learned" VALUES('drift','start','{"kind":"learned","columns":["position"],"states":["left"],"classifier":{"classifier":"oc1","params":{},"model":{"format":"hitab.oc1","version":1,"params":{"impurity":"twoing","restarts":20,"jumps":5,"oblique":true,"prune_fraction":0.1,"se_rule":0.0,"random_state":0},"classes":[0],"n_features":1,"feature_kinds":["continuous"],"periods":[null],"encoding":{"scale":true,"center":[3.0],"spread":[1.0],"categories":[[]]},"tree":[{"counts":[1.0]}]}}}','oc1:00b7cc0a70a7dbc67f9a8912b94dbe273b316d43e4f24a4f41e0f7532b2026c5',1.79753363297942280766e+09);
INSERT INTO "learned" VALUES('drift','left','{"kind":"stay"}','oc1:24eb21ae6b48369c9d30676a77d17c6c756a2cd438fcbd3f99a3b1746edf7f72',1.79753363297942280766e+09);
INSERT INTO "learned" VALUES('drift','right','{"kind":"stay"}','oc1:e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855',1.79753363297942280766e+09);
CREATE TABLE meta (
        key TEXT PRIMARY KEY,
        value TEXT NOT NULL
    );
INSERT INTO "meta" VALUES('basics','line');
INSERT INTO "meta" VALUES('classifier:bounce','knn');
INSERT INTO "meta" VALUES('classifier:drift','oc1');
CREATE TABLE migrations (
        version INTEGER PRIMARY KEY,
        applied REAL NOT NULL
    );
INSERT INTO "migrations" VALUES(1,1.79753363253271055224e+09);
INSERT INTO "migrations" VALUES(2,1.79753363253271055224e+09);
INSERT INTO "migrations" VALUES(3,1.79753363253271055224e+09);
CREATE TABLE status_history (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        example INTEGER NOT NULL REFERENCES examples (id),
        old_status TEXT NOT NULL,
        new_status TEXT NOT NULL,
        changed REAL NOT NULL,
        reason TEXT NOT NULL
    );
CREATE INDEX examples_by_state ON examples (hfa, from_state);
CREATE INDEX examples_by_status ON examples (hfa, status, seq);
CREATE INDEX examples_by_pair ON examples (pair);
CREATE INDEX examples_by_seq ON examples (seq);
CREATE INDEX status_history_by_example ON status_history (example);
CREATE TRIGGER examples_never_deleted BEFORE DELETE ON examples
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes examples: set their status instead'); END;
CREATE TRIGGER examples_immutable
       BEFORE UPDATE OF id, hfa, from_state, to_state, features, kind, agent, tick,
                        episode, pair, created ON examples
       BEGIN SELECT RAISE(ABORT, 'hitab examples are immutable: only their status changes'); END;
CREATE TRIGGER definition_history_kept BEFORE DELETE ON definition_history
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes library history'); END;
CREATE TRIGGER definition_history_immutable BEFORE UPDATE ON definition_history
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites library history'); END;
CREATE TRIGGER status_history_kept BEFORE DELETE ON status_history
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes status history'); END;
CREATE TRIGGER status_history_immutable BEFORE UPDATE ON status_history
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites status history'); END;
CREATE INDEX episodes_by_hfa ON episodes (hfa, id);
CREATE TRIGGER episodes_never_deleted BEFORE DELETE ON episodes
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes recorded episodes'); END;
CREATE TRIGGER episodes_immutable
       BEFORE UPDATE OF id, hfa, agent, level, episode, seed, columns, states, source, started ON episodes
       BEGIN SELECT RAISE(ABORT, 'hitab recorded episodes are immutable: only their end is written'); END;
CREATE TRIGGER episode_ticks_never_deleted BEFORE DELETE ON episode_ticks
       BEGIN SELECT RAISE(ABORT, 'hitab never deletes recorded ticks'); END;
CREATE TRIGGER episode_ticks_immutable BEFORE UPDATE ON episode_ticks
       BEGIN SELECT RAISE(ABORT, 'hitab never rewrites recorded ticks'); END;
DELETE FROM "sqlite_sequence";
INSERT INTO "sqlite_sequence" VALUES('definition_history',5);
INSERT INTO "sqlite_sequence" VALUES('examples',8);
COMMIT;
