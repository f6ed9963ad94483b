#include "server/storage/schema.hpp"

#include <array>

namespace basintwin::server {

namespace {

// Version 1: runs, batches, chunked channels, decompositions and their summaries.
// Timestamps are Unix milliseconds; phases in degrees; channel samples are float64
// little-endian BLOBs of at most chunk_samples samples each (never a row per sample).
constexpr std::string_view kVersion1 = R"sql(
CREATE TABLE batches (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  kind TEXT NOT NULL CHECK (kind IN ('single', 'pair', 'four_phase', 'sweep')),
  label TEXT NOT NULL DEFAULT '',
  phases_json TEXT NOT NULL,
  group_count INTEGER NOT NULL CHECK (group_count >= 0),
  request_json TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('QUEUED', 'RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED')),
  created_at INTEGER NOT NULL,
  finished_at INTEGER
);
CREATE INDEX batches_by_state ON batches (state, id);

CREATE TABLE runs (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  batch_id INTEGER NOT NULL REFERENCES batches (id),
  group_index INTEGER NOT NULL CHECK (group_index >= 0),
  case_name TEXT NOT NULL,
  phase_deg REAL NOT NULL,
  source TEXT NOT NULL CHECK (source IN ('SIMULATED', 'MEASURED')),
  spec_json TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  engine_version TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('QUEUED', 'RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED')),
  progress REAL NOT NULL DEFAULT 0 CHECK (progress >= 0 AND progress <= 1),
  error TEXT NOT NULL DEFAULT '',
  created_at INTEGER NOT NULL,
  started_at INTEGER,
  finished_at INTEGER,
  reused_from INTEGER REFERENCES runs (id)
);
CREATE INDEX runs_by_state ON runs (state, id);
CREATE INDEX runs_by_batch ON runs (batch_id, group_index, phase_deg);
CREATE INDEX runs_by_case ON runs (case_name, id);
CREATE INDEX runs_by_spec ON runs (spec_hash, engine_version, state);

CREATE TABLE channels (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  owner_kind TEXT NOT NULL CHECK (owner_kind IN ('run', 'decomposition')),
  owner_id INTEGER NOT NULL,
  name TEXT NOT NULL,
  start_time REAL NOT NULL,
  dt REAL NOT NULL,
  sample_count INTEGER NOT NULL CHECK (sample_count >= 0),
  chunk_samples INTEGER NOT NULL CHECK (chunk_samples > 0),
  chunk_count INTEGER NOT NULL CHECK (chunk_count >= 0),
  checksum TEXT NOT NULL,
  UNIQUE (owner_kind, owner_id, name)
);

CREATE TABLE channel_chunks (
  channel_id INTEGER NOT NULL REFERENCES channels (id) ON DELETE CASCADE,
  chunk_index INTEGER NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (channel_id, chunk_index)
);

CREATE TABLE decompositions (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  batch_id INTEGER NOT NULL REFERENCES batches (id),
  group_index INTEGER NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('PENDING', 'SUCCEEDED', 'FAILED')),
  run_ids_json TEXT NOT NULL,
  phases_json TEXT NOT NULL,
  analyzer_version TEXT NOT NULL DEFAULT '',
  error TEXT NOT NULL DEFAULT '',
  created_at INTEGER NOT NULL,
  finished_at INTEGER,
  UNIQUE (batch_id, group_index)
);

CREATE TABLE summaries (
  decomposition_id INTEGER PRIMARY KEY REFERENCES decompositions (id),
  summary_json TEXT NOT NULL
);
)sql";

// Version 2: worker leases (issue 11). A run RUNNING under a lease is executed by a remote
// worker (basintwin.v1.WorkerService) that must renew the lease before lease_expires_at
// (Unix ms); lease_ttl_ms is the TTL it was granted, given again after a server restart.
// attempts counts how often the run was started (leased or run locally); executor_job is a
// backend's id for the run (the Slurm job id), '' when none. Channels a worker uploads are
// staged per lease in staged_channels (one float64 little-endian BLOB per channel) and
// become the run's channels only when it completes under that lease.
constexpr std::string_view kVersion2 = R"sql(
ALTER TABLE runs ADD COLUMN attempts INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0);
ALTER TABLE runs ADD COLUMN lease_id TEXT;
ALTER TABLE runs ADD COLUMN lease_worker TEXT NOT NULL DEFAULT '';
ALTER TABLE runs ADD COLUMN lease_expires_at INTEGER;
ALTER TABLE runs ADD COLUMN lease_ttl_ms INTEGER;
ALTER TABLE runs ADD COLUMN executor_job TEXT NOT NULL DEFAULT '';
CREATE INDEX runs_by_lease_expiry ON runs (lease_expires_at) WHERE lease_id IS NOT NULL;

CREATE TABLE staged_channels (
  run_id INTEGER NOT NULL REFERENCES runs (id),
  lease_id TEXT NOT NULL,
  name TEXT NOT NULL,
  start_time REAL NOT NULL,
  dt REAL NOT NULL,
  sample_count INTEGER NOT NULL CHECK (sample_count >= 0),
  data BLOB NOT NULL,
  PRIMARY KEY (run_id, lease_id, name)
);
)sql";

// Version 3: channels.data_hash, the XXH3-64 hash of the stored sample bytes in chunk order
// (16 lowercase hex digits), which reads verify instead of the FNV-1a checksum: XXH3 hashes
// several bytes per cycle where FNV-1a takes several cycles per byte, and verifying was half
// of a fetch. NULL for channels stored before version 3; their FNV-1a checksum is verified.
// `checksum` (FNV-1a 64) stays the public checksum clients see and check.
constexpr std::string_view kVersion3 = R"sql(
ALTER TABLE channels ADD COLUMN data_hash TEXT;
)sql";

// Version 4: calibrations (issue 19, docs/calibration.md "The server job"): one row per
// submitted fit. spec_json is the spec as the server checked it (records inline or by stored
// run id); progress_json the latest iteration's figures; result_json the result value of the
// offline command's result.json, history_json the cost history (one object per iteration),
// floater_json the fitted floater definition, curves_json the fitted and measured series of
// the record and pair targets (decimated); all NULL until the fit ends. attempts counts how
// often the fit was started (a restart after a crash starts it again from the beginning).
constexpr std::string_view kVersion4 = R"sql(
CREATE TABLE calibrations (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  name TEXT NOT NULL,
  label TEXT NOT NULL DEFAULT '',
  spec_json TEXT NOT NULL,
  base_floater TEXT NOT NULL,
  calibrated_floater TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('QUEUED', 'RUNNING', 'SUCCEEDED', 'FAILED', 'CANCELLED')),
  error TEXT NOT NULL DEFAULT '',
  attempts INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
  progress_json TEXT NOT NULL DEFAULT '{}',
  result_json TEXT,
  history_json TEXT,
  floater_json TEXT,
  curves_json TEXT,
  created_at INTEGER NOT NULL,
  started_at INTEGER,
  finished_at INTEGER
);
CREATE INDEX calibrations_by_state ON calibrations (state, id);
CREATE INDEX calibrations_by_floater ON calibrations (calibrated_floater, state);
)sql";

// Version 5: runs.version counts the writes of a run's row (1 when inserted; every UPDATE adds
// 1 in the same statement), so the records a write returns (UPDATE ... RETURNING) can be
// ordered: watchers are never handed a record older than one they already saw. Rows stored
// before version 5 start at 1.
constexpr std::string_view kVersion5 = R"sql(
ALTER TABLE runs ADD COLUMN version INTEGER NOT NULL DEFAULT 1;
)sql";

constexpr std::array<std::string_view, 5> kMigrations{kVersion1, kVersion2, kVersion3, kVersion4,
                                                      kVersion5};

}  // namespace

std::span<const std::string_view> schema_migrations() { return kMigrations; }

}  // namespace basintwin::server
