// Store's job queue, apart from Store.cpp (which is near the size limit).
#include "storage/Store.h"

#include "storage/Dialect.h"
#include "storage/JobListener.h"
#include "storage/WebhookOutbox.h"

namespace towerscan::storage {
namespace {

const std::string kJobsQueuedNotify =
    std::string("SELECT pg_notify('") + std::string(kJobsChannel) + "', '')";

const std::string kJobColumns =
    "id, scan_id, state, stage, progress, error, attempts, cancel_requested, created_at, "
    "started_at, finished_at, updated_at, lease_owner FROM jobs ";

// kJobColumns without " FROM jobs", for RETURNING.
std::string returnedJobColumns() {
  return " RETURNING " + kJobColumns.substr(0, kJobColumns.find(" FROM"));
}

// The write of a job's end state (or progress) by its lease's holder: only while the job
// still runs under that lease.
std::string heldBy(const std::string& holder) {
  return holder.empty() ? "" : " AND state = 'running' AND lease_owner = ?";
}

// Binds heldBy's holder (when given) as parameter `index`, runs, and says whether a row changed.
bool runHeld(Connection& db, Statement& s, int index, const std::string& holder) {
  if (!holder.empty()) s.bind(index, holder);
  s.run();
  return db.changes() > 0;
}

JobRow toJobRow(const Statement& s) {
  JobRow r;
  r.id = s.integer(0);
  r.scan_id = s.integer(1);
  r.state = parseJobState(s.text(2)).value_or(JobState::Failed);
  r.stage = s.text(3);
  r.progress = s.real(4);
  r.error = s.optionalText(5);
  r.attempts = s.integer(6);
  r.cancel_requested = s.integer(7) != 0;
  r.created_at = s.text(8);
  r.started_at = s.optionalText(9);
  r.finished_at = s.optionalText(10);
  r.updated_at = s.text(11);
  r.lease_owner = s.optionalText(12);
  return r;
}

}  // namespace

std::optional<JobRow> Store::job(Id id) {
  return with([&](Connection& db) -> std::optional<JobRow> {
    Statement s(db, "SELECT " + kJobColumns + "WHERE id = ?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return toJobRow(s);
  });
}

std::optional<JobRow> Store::latestJobOfScan(Id scan_id) {
  return with([&](Connection& db) -> std::optional<JobRow> {
    Statement s(db, "SELECT " + kJobColumns + "WHERE scan_id = ? ORDER BY id DESC LIMIT 1");
    s.bind(1, scan_id);
    if (!s.step()) return std::nullopt;
    return toJobRow(s);
  });
}

std::vector<JobRow> Store::jobs(std::optional<JobState> state, std::int64_t limit,
                                std::int64_t offset) {
  return with([&](Connection& db) {
    Statement s(
        db, "SELECT " + kJobColumns +
                "WHERE (CAST(?1 AS TEXT) IS NULL OR state = ?1) ORDER BY id LIMIT ?2 OFFSET ?3");
    if (state) {
      s.bind(1, jobStateName(*state));
    } else {
      s.bindNull(1);
    }
    s.bind(2, limit).bind(3, offset);
    std::vector<JobRow> rows;
    while (s.step()) rows.push_back(toJobRow(s));
    return rows;
  });
}

std::int64_t Store::countJobs(std::optional<JobState> state) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT COUNT(*) FROM jobs WHERE (CAST(?1 AS TEXT) IS NULL OR state = ?1)");
    if (state) {
      s.bind(1, jobStateName(*state));
    } else {
      s.bindNull(1);
    }
    s.step();
    return s.integer(0);
  });
}

std::optional<JobRow> Store::claimNextJob(const JobClaim& claim) {
  return with([&](Connection& db) -> std::optional<JobRow> {
    // A running job whose holder stopped renewing (killed, cut off) is taken like a queued
    // one while it has attempts left; expireLapsedJobs ends the others.
    const std::string takeable = std::string("(state = 'queued' OR (state = 'running' AND ") +
                                 "COALESCE(lease_expires_ms, 0) < " + nowMs(db) +
                                 " AND cancel_requested = 0 AND attempts < ?3))";
    Statement s(db, std::string("UPDATE jobs SET state = 'running', attempts = attempts + 1, "
                                "stage = 'queued', progress = 0, lease_owner = CAST(?1 AS TEXT) "
                                "|| '/' || CAST(attempts + 1 AS TEXT), lease_expires_ms = ") +
                        nowMs(db) + " + ?2, started_at = " + now(db) + ", updated_at = " + now(db) +
                        " WHERE id = (SELECT id FROM jobs WHERE " + takeable +
                        " ORDER BY id LIMIT 1" + lockRows(db, true) + ") AND " + takeable +
                        returnedJobColumns());
    s.bind(1, claim.node).bind(2, claim.lease_ms).bind(3, claim.max_attempts);
    if (!s.step()) return std::nullopt;
    JobRow row = toJobRow(s);
    s.run();
    return row;
  });
}

std::vector<JobRow> Store::expireLapsedJobs(std::int64_t max_attempts) {
  return with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET state = CASE WHEN cancel_requested <> 0 THEN "
                                "'cancelled' ELSE 'failed' END, error = CASE WHEN "
                                "cancel_requested <> 0 THEN 'cancelled on request' ELSE "
                                "'the analysis did not finish in ' || CAST(attempts AS TEXT) || "
                                "' attempt(s): each time its worker stopped renewing the job''s "
                                "lease (the node died, was killed or lost the database)' END, "
                                "cancel_requested = 0, finished_at = ") +
                        now(db) + ", updated_at = " + now(db) +
                        " WHERE state = 'running' AND COALESCE(lease_expires_ms, 0) < " +
                        nowMs(db) + " AND (cancel_requested <> 0 OR attempts >= ?)" +
                        returnedJobColumns());
    Transaction tx(db);
    s.bind(1, max_attempts);
    std::vector<JobRow> rows;
    while (s.step()) rows.push_back(toJobRow(s));
    for (const JobRow& row : rows) {
      if (row.state == JobState::Failed) queueJobEvent(db, row.id, "job.failed");
    }
    tx.commit();
    return rows;
  });
}

LeaseState Store::renewLease(Id job_id, const std::string& holder, std::int64_t lease_ms) {
  return with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET lease_expires_ms = ") + nowMs(db) +
                        " + ? WHERE id = ? AND state = 'running' AND lease_owner = ? "
                        "RETURNING cancel_requested");
    s.bind(1, lease_ms).bind(2, job_id).bind(3, holder);
    if (!s.step()) return LeaseState::Lost;
    const bool cancel = s.integer(0) != 0;
    s.run();
    return cancel ? LeaseState::CancelRequested : LeaseState::Held;
  });
}

std::optional<std::int64_t> Store::msUntilNextLapse() {
  return with([&](Connection& db) {
    Statement s(db, std::string("SELECT MIN(COALESCE(lease_expires_ms, 0)) - ") + nowMs(db) +
                        " FROM jobs WHERE state = 'running'");
    s.step();
    return s.optionalInteger(0);
  });
}

void Store::notifyJobQueued() {
  try {
    with([&](Connection& db) {
      if (db.backend() == Backend::Postgres) Statement(db, kJobsQueuedNotify).run();
    });
  } catch (const DbError&) {
    // The job is queued; the idle workers' fallback poll finds it.
  }
}

bool Store::updateProgress(Id job_id, const std::string& stage, double progress,
                           const std::string& holder) {
  return with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET stage = ?, progress = ?, updated_at = ") +
                        now(db) + " WHERE id = ? AND state = 'running'" + heldBy(holder));
    s.bind(1, stage).bind(2, progress).bind(3, job_id);
    return runHeld(db, s, 4, holder);
  });
}

bool Store::completeJob(Id job_id, Id scan_id, const std::string& analysis_json, bool has_upper,
                        bool has_lower, const std::string& holder) {
  return with([&](Connection& db) {
    Transaction tx(db);
    Statement end(db, std::string("UPDATE jobs SET state = 'succeeded', stage = 'done', "
                                  "progress = 1, error = NULL, finished_at = ") +
                          now(db) + ", updated_at = " + now(db) + " WHERE id = ?" + heldBy(holder));
    end.bind(1, job_id);
    if (!runHeld(db, end, 2, holder) && !holder.empty()) return false;  // rolled back
    Statement(db,
              std::string("INSERT INTO face_analyses (scan_id, analysis_json, has_upper, "
                          "has_lower, created_at) VALUES (?, ?, ?, ?, ") +
                  now(db) +
                  ") ON CONFLICT (scan_id) DO UPDATE SET analysis_json = excluded.analysis_json, "
                  "has_upper = excluded.has_upper, has_lower = excluded.has_lower, "
                  "created_at = excluded.created_at")
        .bind(1, scan_id)
        .bind(2, analysis_json)
        .bind(3, has_upper ? 1 : 0)
        .bind(4, has_lower ? 1 : 0)
        .run();
    queueJobEvent(db, job_id, "job.succeeded");
    tx.commit();
    return true;
  });
}

bool Store::failJob(Id job_id, const std::string& error, const std::string& holder) {
  return with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET state = 'failed', error = ?, finished_at = ") +
                        now(db) + ", updated_at = " + now(db) + " WHERE id = ?" + heldBy(holder));
    Transaction tx(db);
    s.bind(1, error).bind(2, job_id);
    if (!runHeld(db, s, 3, holder)) return false;  // rolled back
    queueJobEvent(db, job_id, "job.failed");
    tx.commit();
    return true;
  });
}

bool Store::markCancelled(Id job_id, const std::string& holder) {
  return with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET state = 'cancelled', cancel_requested = 0, "
                                "error = 'cancelled on request', finished_at = ") +
                        now(db) + ", updated_at = " + now(db) + " WHERE id = ?" + heldBy(holder));
    s.bind(1, job_id);
    return runHeld(db, s, 2, holder);
  });
}

bool Store::requeueJob(Id job_id, const std::string& holder) {
  const bool requeued = with([&](Connection& db) {
    Statement s(db, std::string("UPDATE jobs SET state = 'queued', stage = '', progress = 0, "
                                "updated_at = ") +
                        now(db) + " WHERE id = ? AND state = 'running'" + heldBy(holder));
    s.bind(1, job_id);
    return runHeld(db, s, 2, holder);
  });
  // Another node's idle worker may take it at once.
  if (requeued) notifyJobQueued();
  return requeued;
}

int Store::requeueRunningJobs() {
  return with([&](Connection& db) {
    Statement(db, std::string("UPDATE jobs SET state = CASE WHEN cancel_requested <> 0 THEN "
                              "'cancelled' ELSE 'queued' END, stage = '', progress = 0, "
                              "updated_at = ") +
                      now(db) + " WHERE state = 'running'")
        .run();
    return db.changes();
  });
}

JobChange Store::requestCancel(Id job_id) {
  return with([&](Connection& db) {
    Transaction tx(db);
    Statement s(db, std::string("SELECT state FROM jobs WHERE id = ?") + lockRows(db, false));
    s.bind(1, job_id);
    if (!s.step()) return JobChange::NotFound;
    const auto state = parseJobState(s.text(0));
    if (state == JobState::Queued) {
      Statement(db, std::string("UPDATE jobs SET state = 'cancelled', error = 'cancelled on "
                                "request', finished_at = ") +
                        now(db) + ", updated_at = " + now(db) + " WHERE id = ?")
          .bind(1, job_id)
          .run();
    } else if (state == JobState::Running) {
      Statement(db, std::string("UPDATE jobs SET cancel_requested = 1, updated_at = ") + now(db) +
                        " WHERE id = ?")
          .bind(1, job_id)
          .run();
    } else {
      return JobChange::WrongState;
    }
    tx.commit();
    return JobChange::Done;
  });
}

bool Store::cancelRequested(Id job_id) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT cancel_requested FROM jobs WHERE id = ?");
    s.bind(1, job_id);
    return s.step() && s.integer(0) != 0;
  });
}

JobChange Store::retryJob(Id job_id) {
  return with([&](Connection& db) {
    Transaction tx(db);
    Statement s(db, std::string("SELECT state FROM jobs WHERE id = ?") + lockRows(db, false));
    s.bind(1, job_id);
    if (!s.step()) return JobChange::NotFound;
    const auto state = parseJobState(s.text(0));
    if (state != JobState::Failed && state != JobState::Cancelled) return JobChange::WrongState;
    Statement(db, std::string("UPDATE jobs SET state = 'queued', stage = '', progress = 0, "
                              "error = NULL, cancel_requested = 0, started_at = NULL, "
                              "finished_at = NULL, updated_at = ") +
                      now(db) + " WHERE id = ?")
        .bind(1, job_id)
        .run();
    // Delivered at commit, to the idle workers of every node.
    if (db.backend() == Backend::Postgres) Statement(db, kJobsQueuedNotify).run();
    tx.commit();
    return JobChange::Done;
  });
}

}  // namespace towerscan::storage
