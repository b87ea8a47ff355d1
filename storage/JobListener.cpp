#include "storage/JobListener.h"

#include "storage/PostgresDatabase.h"

#include <libpq-fe.h>
#include <poll.h>
#include <cerrno>

namespace towerscan::storage {
namespace {

// Drops every pending notification; true when there was one.
bool drain(PGconn* conn) {
  bool heard = false;
  while (PGnotify* note = PQnotifies(conn)) {
    heard = true;
    PQfreemem(note);
  }
  return heard;
}

}  // namespace

JobListener::JobListener(const std::string& url) : db_(std::make_unique<PostgresDatabase>(url)) {
  db_->exec("LISTEN " + std::string(kJobsChannel));
}

JobListener::~JobListener() = default;

bool JobListener::wait(std::chrono::milliseconds timeout) {
  PGconn* conn = db_->handle();
  if (drain(conn)) return true;
  pollfd ready{PQsocket(conn), POLLIN, 0};
  if (ready.fd < 0) throw DbError("the job listener's connection is closed", DbError::Kind::Other);
  const int n = ::poll(&ready, 1, static_cast<int>(timeout.count()));
  if (n < 0 && errno != EINTR) {
    throw DbError("the job listener cannot wait on its connection", DbError::Kind::Other);
  }
  if (n <= 0) return false;
  if (PQconsumeInput(conn) == 0) {
    throw DbError(std::string("the job listener lost its connection: ") + PQerrorMessage(conn),
                  DbError::Kind::Other);
  }
  return drain(conn);
}

}  // namespace towerscan::storage
