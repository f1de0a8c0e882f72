-- The wetsweep store, schema version 5 (2: idempotency keys; 3: the rho rule's second opinion on
-- runs and points; 4: runs continued to longer horizons; 5: the states checked). Compiled into the binary (orchestrator/store/store.cpp);
-- a database is stamped with PRAGMA application_id = 0x57535750 ('WSWP') and
-- PRAGMA user_version = the schema version, so a foreign or newer file is refused, never
-- overwritten. Times are Unix seconds (REAL). States use the workflow vocabulary:
-- studies and points: queued, running, complete, failed, canceled; runs: queued, running,
-- done, failed, canceled.

CREATE TABLE studies (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  spec_json   TEXT NOT NULL,           -- the spec as submitted
  priority    INTEGER NOT NULL,
  status      TEXT NOT NULL,
  message     TEXT NOT NULL DEFAULT '', -- why it failed or was canceled
  created_at  REAL NOT NULL,
  updated_at  REAL NOT NULL,
  finished_at REAL
);

-- One grid point of a study and the state of its F_ex estimate.
CREATE TABLE points (
  id          INTEGER PRIMARY KEY,
  study_id    INTEGER NOT NULL REFERENCES studies(id),
  idx         INTEGER NOT NULL,         -- position in the study's canonical order
  L REAL NOT NULL, h REAL NOT NULL, E_cb REAL NOT NULL, s_cb REAL NOT NULL,
  N           INTEGER NOT NULL,
  seed        TEXT NOT NULL,            -- the point's seed (uint64 as decimal text)
  point_json  TEXT NOT NULL,            -- scene (F = 0), estimator settings, criterion, batch
  status      TEXT NOT NULL,
  round       INTEGER NOT NULL DEFAULT 0, -- rounds of proposals made so far
  bracketed   INTEGER NOT NULL DEFAULT 0,
  F_ex REAL, lo REAL, hi REAL, w REAL, w_rel REAL, -- NULL until something is known; hi NULL = open
  runs        INTEGER NOT NULL DEFAULT 0,
  undecided   INTEGER NOT NULL DEFAULT 0,
  cpu_s       REAL NOT NULL DEFAULT 0,
  stop_reason TEXT NOT NULL DEFAULT '',
  message     TEXT NOT NULL DEFAULT '',
  updated_at  REAL NOT NULL,
  -- The second opinion: F_ex from the same estimator on the runs' rho-rule verdicts, and how
  -- many of the point's done runs the two rules call differently.
  F_ex_rho REAL, lo_rho REAL, hi_rho REAL,
  disagreeing INTEGER NOT NULL DEFAULT 0,
  UNIQUE (study_id, idx)
);

-- One engine run. A run is identified by what determines its result: the scene (with F and
-- seed), the judging, and the engine version; the same run wanted by two points (of one
-- study or of two) is computed once.
CREATE TABLE runs (
  id             INTEGER PRIMARY KEY,
  run_key        TEXT NOT NULL,        -- hash of scene_json + judge + engine_version
  engine_version TEXT NOT NULL,
  scene_json     TEXT NOT NULL,        -- the scene file the child runs (F and seed included)
  F              REAL NOT NULL,
  seed           TEXT NOT NULL,
  status         TEXT NOT NULL,
  outcome        TEXT,                 -- flowing, arrested, undecided (done runs)
  stop_reason    TEXT NOT NULL DEFAULT '',  -- decided, t_max; or why it failed
  verdict        TEXT NOT NULL DEFAULT '',  -- the criterion's reason in words (the E_y* rule)
  outcome_rho    TEXT,                 -- the rho rule's second opinion (done runs)
  verdict_rho    TEXT NOT NULL DEFAULT '',
  t_decided_rho  REAL,
  t_decided REAL, t_end REAL,
  events         INTEGER NOT NULL DEFAULT 0,
  cpu_s          REAL NOT NULL DEFAULT 0,   -- all attempts
  wall_s         REAL NOT NULL DEFAULT 0,
  attempts       INTEGER NOT NULL DEFAULT 0,   -- starts (a daemon restart counts too)
  failures       INTEGER NOT NULL DEFAULT 0,   -- attempts that ended badly (retried up to a limit)
  host           TEXT NOT NULL DEFAULT '',
  dir            TEXT NOT NULL,        -- run directory: scene.json, checkpoint.bin, result.json, logs
  job_id         TEXT NOT NULL DEFAULT '', -- the executor's handle (pid, Slurm job id)
  summary_json   TEXT,                 -- summary observables (ledger, counters, last sample, C_f)
  series_json    TEXT,                 -- {"t":[...],"E_x":[...],"E_y":[...],"E_z":[...],"P_y":[...],"E_y_star":[...],"c1":[...],"ceiling_hits":[...]}; runs stored since 0.1.0 of 2026-12-24 also carry the columns a criterion reads (work, ruptures, collisions, ...: samples_of_series)
  created_at     REAL NOT NULL,
  started_at     REAL,
  finished_at    REAL,
  -- Continuation (version 4): an undecided run resumed from its checkpoint to a longer horizon
  -- keeps its row (it is the same trajectory). horizon: the t_max it was (or is being) run to,
  -- NULL = its scene's t_max; continued_from: what it was at each earlier horizon it was
  -- continued from (undecided), a JSON array [{"T": 40, "events": ..., "cpu_s": ...}, ...]
  -- ('' = never continued), so a point watching it only that long sees it as it was then.
  horizon        REAL,
  continued_from TEXT NOT NULL DEFAULT '',
  UNIQUE (run_key)
);

-- Which points use which runs, and in which round of proposals they were asked for.
CREATE TABLE point_runs (
  point_id INTEGER NOT NULL REFERENCES points(id),
  run_id   INTEGER NOT NULL REFERENCES runs(id),
  round    INTEGER NOT NULL,
  horizon  REAL,    -- how long this point watches the run (version 4; NULL: its scene's t_max)
  PRIMARY KEY (point_id, run_id)
);

-- What happened, in order: submissions, starts, ends, retries, cancels, daemon starts.
CREATE TABLE events (
  id       INTEGER PRIMARY KEY,
  at       REAL NOT NULL,
  kind     TEXT NOT NULL,
  study_id INTEGER, point_id INTEGER, run_id INTEGER,
  message  TEXT NOT NULL DEFAULT ''
);

-- Idempotency-Key headers of POST /api/studies (version 2): a retried submission with the
-- same key finds the study the first one made. Kept for as long as the study.
CREATE TABLE idempotency_keys (
  key        TEXT PRIMARY KEY,
  study_id   INTEGER NOT NULL REFERENCES studies(id),
  created_at REAL NOT NULL
);

CREATE INDEX points_by_study ON points(study_id, idx);
CREATE INDEX runs_by_status ON runs(status);
CREATE INDEX point_runs_by_run ON point_runs(run_id);
CREATE INDEX events_by_run ON events(run_id);
CREATE INDEX events_by_study ON events(study_id);

-- The states (version 5): a status or verdict outside its vocabulary is refused by SQLite itself,
-- whoever writes it (orchestrator/store/states.hpp is the code's side). Triggers rather than
-- CHECK constraints, so that a migrated store has exactly the rules of a new one (SQLite cannot
-- add a CHECK to an existing table).
CREATE TRIGGER studies_status_insert BEFORE INSERT ON studies WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'studies.status must be one of queued, running, complete, failed, canceled'); END;
CREATE TRIGGER studies_status_update BEFORE UPDATE OF status ON studies WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'studies.status must be one of queued, running, complete, failed, canceled'); END;
CREATE TRIGGER points_status_insert BEFORE INSERT ON points WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'points.status must be one of queued, running, complete, failed, canceled'); END;
CREATE TRIGGER points_status_update BEFORE UPDATE OF status ON points WHEN NEW.status NOT IN ('queued','running','complete','failed','canceled') BEGIN SELECT RAISE(ABORT, 'points.status must be one of queued, running, complete, failed, canceled'); END;
CREATE TRIGGER runs_states_insert BEFORE INSERT ON runs WHEN NEW.status NOT IN ('queued','running','done','failed','canceled') OR IFNULL(NEW.outcome,'') NOT IN ('','flowing','arrested','undecided') OR IFNULL(NEW.outcome_rho,'') NOT IN ('','flowing','arrested','undecided') BEGIN SELECT RAISE(ABORT, 'runs.status must be one of queued, running, done, failed, canceled and runs.outcome, outcome_rho one of flowing, arrested, undecided'); END;
CREATE TRIGGER runs_states_update BEFORE UPDATE OF status, outcome, outcome_rho ON runs WHEN NEW.status NOT IN ('queued','running','done','failed','canceled') OR IFNULL(NEW.outcome,'') NOT IN ('','flowing','arrested','undecided') OR IFNULL(NEW.outcome_rho,'') NOT IN ('','flowing','arrested','undecided') BEGIN SELECT RAISE(ABORT, 'runs.status must be one of queued, running, done, failed, canceled and runs.outcome, outcome_rho one of flowing, arrested, undecided'); END;
