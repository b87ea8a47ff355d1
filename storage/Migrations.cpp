#include "storage/Migrations.h"

#include <array>

namespace towerscan::storage {
namespace {

constexpr std::string_view kV1 = R"sql(
CREATE TABLE towers (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  created_at TEXT NOT NULL
);
CREATE TABLE segments (
  id INTEGER PRIMARY KEY,
  tower_id INTEGER NOT NULL REFERENCES towers(id),
  name TEXT NOT NULL,
  "order" INTEGER,
  created_at TEXT NOT NULL,
  UNIQUE (tower_id, name)
);
CREATE TABLE scans (
  id INTEGER PRIMARY KEY,
  segment_id INTEGER NOT NULL REFERENCES segments(id),
  units TEXT NOT NULL,
  format TEXT NOT NULL,
  file_path TEXT NOT NULL,
  original_name TEXT,
  size_bytes INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  idempotency_key TEXT UNIQUE,
  response_status INTEGER,
  response_body TEXT,
  created_at TEXT NOT NULL
);
CREATE TABLE jobs (
  id INTEGER PRIMARY KEY,
  scan_id INTEGER NOT NULL REFERENCES scans(id),
  state TEXT NOT NULL CHECK (state IN ('queued','running','succeeded','failed','cancelled')),
  stage TEXT NOT NULL DEFAULT '',
  progress REAL NOT NULL DEFAULT 0,
  error TEXT,
  attempts INTEGER NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL,
  started_at TEXT,
  finished_at TEXT,
  updated_at TEXT NOT NULL
);
CREATE INDEX jobs_state ON jobs(state, id);
CREATE INDEX jobs_scan ON jobs(scan_id);
CREATE TABLE face_analyses (
  scan_id INTEGER PRIMARY KEY REFERENCES scans(id),
  analysis_json TEXT NOT NULL,
  has_upper INTEGER NOT NULL,
  has_lower INTEGER NOT NULL,
  created_at TEXT NOT NULL
);
CREATE TABLE assembly_checks (
  id INTEGER PRIMARY KEY,
  upper_scan INTEGER NOT NULL REFERENCES scans(id),
  lower_scan INTEGER NOT NULL REFERENCES scans(id),
  tolerance_mm REAL NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('pending','succeeded','failed')),
  error TEXT,
  report_json TEXT,
  automatic INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL,
  finished_at TEXT
);
CREATE INDEX checks_upper ON assembly_checks(upper_scan);
CREATE INDEX checks_lower ON assembly_checks(lower_scan);
)sql";

// An even sample of each end face's points (plan frame, float x,y pairs, native byte order)
// for the face pictures; kept apart so that the analysis JSON stays lean.
constexpr std::string_view kV2 = R"sql(
CREATE TABLE face_samples (
  scan_id INTEGER NOT NULL REFERENCES scans(id),
  side TEXT NOT NULL CHECK (side IN ('upper','lower')),
  xy BLOB NOT NULL,
  PRIMARY KEY (scan_id, side)
);
)sql";

// Multi-station scans: every station file of a scan (the scan's own file_path is station 1),
// and whether the worker refines the stations by ICP.
constexpr std::string_view kV3 = R"sql(
CREATE TABLE station_files (
  scan_id INTEGER NOT NULL REFERENCES scans(id),
  idx INTEGER NOT NULL,
  path TEXT NOT NULL,
  format TEXT NOT NULL,
  original_name TEXT,
  size_bytes INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  transform_json TEXT,
  PRIMARY KEY (scan_id, idx)
);
ALTER TABLE scans ADD COLUMN register_method TEXT NOT NULL DEFAULT 'none';
)sql";

// Seating (issue 13): each scan's orientation hint (its design x direction in its own frame,
// "x,y,z"), and how each check places N+1 on N.
constexpr std::string_view kV4 = R"sql(
ALTER TABLE scans ADD COLUMN design_x TEXT;
ALTER TABLE assembly_checks ADD COLUMN mode TEXT NOT NULL DEFAULT 'seated'
  CHECK (mode IN ('seated','site'));
ALTER TABLE assembly_checks ADD COLUMN rule TEXT NOT NULL DEFAULT 'least_squares_corners'
  CHECK (rule IN ('least_squares_corners','centroid_long_sides','minimax_corners'));
ALTER TABLE assembly_checks ADD COLUMN contact_gap_mm REAL NOT NULL DEFAULT 0.5;
)sql";

// Each tower's tolerance of its automatic checks, mm; NULL: the server's default.
constexpr std::string_view kV5 = R"sql(
ALTER TABLE towers ADD COLUMN tolerance_mm REAL CHECK (tolerance_mm IS NULL OR tolerance_mm > 0);
)sql";

// Each tower's erection tolerances (issue 18); NULL: the server's default.
constexpr std::string_view kV6 = R"sql(
ALTER TABLE towers ADD COLUMN verticality_ratio REAL
  CHECK (verticality_ratio IS NULL OR verticality_ratio > 0);
ALTER TABLE towers ADD COLUMN verticality_mm REAL
  CHECK (verticality_mm IS NULL OR verticality_mm >= 0);
ALTER TABLE towers ADD COLUMN corner_step_mm REAL
  CHECK (corner_step_mm IS NULL OR corner_step_mm >= 0);
ALTER TABLE towers ADD COLUMN min_contact_ratio REAL
  CHECK (min_contact_ratio IS NULL OR (min_contact_ratio >= 0 AND min_contact_ratio <= 1));
ALTER TABLE towers ADD COLUMN max_shim_mm REAL CHECK (max_shim_mm IS NULL OR max_shim_mm >= 0);
)sql";

// Webhooks (issue 19): each tower's and scan's callback URL, the tower's last erection verdict
// (so a change is an event), and the outbox of deliveries, written with the state change.
constexpr std::string_view kV7 = R"sql(
ALTER TABLE towers ADD COLUMN callback_url TEXT;
ALTER TABLE towers ADD COLUMN verdict TEXT CHECK (verdict IS NULL OR verdict IN ('pass','fail'));
ALTER TABLE scans ADD COLUMN callback_url TEXT;
CREATE TABLE webhook_deliveries (
  id INTEGER PRIMARY KEY,
  delivery_id TEXT NOT NULL UNIQUE,
  event_type TEXT NOT NULL,
  url TEXT NOT NULL,
  data_json TEXT NOT NULL,
  tower TEXT,
  state TEXT NOT NULL CHECK (state IN ('pending','delivering','delivered','failed')),
  attempts INTEGER NOT NULL DEFAULT 0,
  next_attempt_at TEXT NOT NULL,
  claimed_until TEXT,
  last_status INTEGER,
  last_error TEXT,
  created_at TEXT NOT NULL,
  finished_at TEXT
);
CREATE INDEX webhook_deliveries_due ON webhook_deliveries (state, next_attempt_at);
)sql";

// Job leases (issue 17): the holder of a running job ("NODE/ATTEMPT") and when its lease
// lapses, ms since the epoch on the database's clock; a lapsed job may be taken over.
constexpr std::string_view kV8 = R"sql(
ALTER TABLE jobs ADD COLUMN lease_owner TEXT;
ALTER TABLE jobs ADD COLUMN lease_expires_ms INTEGER;
)sql";

constexpr std::array kMigrations = {Migration{1, kV1}, Migration{2, kV2}, Migration{3, kV3},
                                    Migration{4, kV4}, Migration{5, kV5}, Migration{6, kV6},
                                    Migration{7, kV7}, Migration{8, kV8}};

}  // namespace

std::span<const Migration> sqliteMigrations() {
  return kMigrations;
}

std::span<const Migration> migrations(Backend backend) {
  return backend == Backend::Postgres ? postgresMigrations() : sqliteMigrations();
}

}  // namespace towerscan::storage
