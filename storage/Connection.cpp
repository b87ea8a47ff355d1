#include "storage/Connection.h"

#include "storage/Migrations.h"

#include <sqlite3.h>

namespace towerscan::storage {
namespace {

DbError::Kind sqliteKind(int code) {
  switch (code & 0xff) {
    case SQLITE_CONSTRAINT:
      return DbError::Kind::Constraint;
    case SQLITE_FULL:
      return DbError::Kind::Full;
    default:
      return DbError::Kind::Other;
  }
}

}  // namespace

DbError::DbError(const std::string& message, int code)
    : std::runtime_error(message), code_(code), kind_(sqliteKind(code)) {}

int Connection::schemaVersion() {
  exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
  Statement s(*this, "SELECT COALESCE(MAX(version), 0) FROM schema_version");
  return s.step() ? static_cast<int>(s.integer(0)) : 0;
}

int Connection::migrate() {
  int applied = 0;
  for (const Migration& m : migrations(backend())) {
    Transaction tx(*this);
    // Read inside the write transaction so two processes cannot both apply it.
    if (m.version <= schemaVersion()) continue;
    exec(std::string(m.sql));
    Statement(*this, "INSERT INTO schema_version (version) VALUES (?)").bind(1, m.version).run();
    tx.commit();
    ++applied;
  }
  return applied;
}

Transaction::Transaction(Connection& db) : db_(db) {
  db_.begin();
}

Transaction::~Transaction() {
  if (!done_) {
    try {
      db_.exec("ROLLBACK");
    } catch (const DbError&) {
      // The connection already rolled back (e.g. after SQLITE_FULL) or is lost.
    }
  }
}

void Transaction::commit() {
  db_.exec("COMMIT");
  done_ = true;
}

}  // namespace towerscan::storage
