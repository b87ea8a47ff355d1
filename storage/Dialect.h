#pragma once
/// The few places where Store's SQL differs between SQLite and PostgreSQL.

#include "storage/Connection.h"

#include <string>

namespace towerscan::storage {

// Locks the rows a read in a write transaction returns, against the writers that take no
// transaction (claimNextJob, which skips them): PostgreSQL only, SQLite has one writer.
inline std::string lockRows(const Connection& db, bool skip_locked) {
  if (db.backend() != Backend::Postgres) return {};
  return skip_locked ? " FOR UPDATE SKIP LOCKED" : " FOR UPDATE";
}

// A boolean member of a JSON text column, as 1/0 (SQLite's json_extract) or a boolean, each of
// which compares equal to a bound 1 or 0.
inline std::string jsonBoolean(const Connection& db, const std::string& column,
                               const std::string& member) {
  return db.backend() == Backend::Postgres
             ? "((" + column + ")::jsonb ->> '" + member + "')::boolean"
             : "json_extract(" + column + ", '$." + member + "')";
}

// The current UTC time as SQLite's strftime writes it: 2026-12-22T06:11:10.123Z.
inline const char* now(const Connection& db) {
  return db.backend() == Backend::Postgres ? "to_char(statement_timestamp() AT TIME ZONE 'UTC', "
                                             "'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"')"
                                           : "strftime('%Y-%m-%dT%H:%M:%fZ','now')";
}

// The current time as ms since the epoch, on the database's clock (one clock for every node's
// job leases).
inline const char* nowMs(const Connection& db) {
  return db.backend() == Backend::Postgres
             ? "CAST(EXTRACT(EPOCH FROM statement_timestamp()) * 1000 AS BIGINT)"
             : "CAST((julianday('now') - 2440587.5) * 86400000.0 AS INTEGER)";
}

}  // namespace towerscan::storage
