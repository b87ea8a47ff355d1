// The webhook outbox (issue 19): callback URLs, each tower's last verdict, and the deliveries,
// claimed by one node at a time. The events are written by the state changes' transactions
// (WebhookOutbox.h); their `data` is built by the database (json_object on SQLite,
// json_build_object on PostgreSQL, both keeping the keys' order) from the rows just written.
#include "storage/Dialect.h"
#include "storage/Store.h"
#include "storage/WebhookOutbox.h"

#include <openssl/rand.h>

#include <array>

namespace towerscan::storage {
namespace {

constexpr std::array<std::string_view, 4> kDeliveryStateNames = {"pending", "delivering",
                                                                 "delivered", "failed"};

const std::string kDeliveryColumns =
    "id, delivery_id, event_type, url, data_json, tower, state, attempts, next_attempt_at, "
    "last_status, last_error, created_at, finished_at";

WebhookDeliveryRow toDeliveryRow(const Statement& s) {
  WebhookDeliveryRow r;
  r.id = s.integer(0);
  r.delivery_id = s.text(1);
  r.type = s.text(2);
  r.url = s.text(3);
  r.data_json = s.text(4);
  r.tower = s.optionalText(5);
  r.state = parseDeliveryState(s.text(6)).value_or(DeliveryState::Failed);
  r.attempts = s.integer(7);
  r.next_attempt_at = s.text(8);
  r.last_status = s.optionalInteger(9);
  r.last_error = s.optionalText(10);
  r.created_at = s.text(11);
  r.finished_at = s.optionalText(12);
  return r;
}

// 128 random bits as hex: unguessable and unique without a central counter.
std::string newDeliveryId() {
  std::array<unsigned char, 16> bytes{};
  if (RAND_bytes(bytes.data(), static_cast<int>(bytes.size())) != 1) {
    throw DbError("no random bytes for a webhook delivery id", DbError::Kind::Other);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id;
  for (const unsigned char b : bytes) {
    id += kHex[b >> 4];
    id += kHex[b & 15];
  }
  return id;
}

std::string jsonObject(const Connection& db) {
  return db.backend() == Backend::Postgres ? "json_build_object" : "json_object";
}

// An integer flag column as a JSON boolean inside jsonObject.
std::string jsonFlag(const Connection& db, const std::string& column) {
  return db.backend() == Backend::Postgres
             ? "(" + column + " <> 0)"
             : "json(CASE WHEN " + column + " <> 0 THEN 'true' ELSE 'false' END)";
}

const std::string kInsertSelect =
    "INSERT INTO webhook_deliveries (delivery_id, event_type, url, data_json, tower, state, "
    "next_attempt_at, created_at) SELECT CAST(?1 AS TEXT), CAST(?2 AS TEXT), ";

}  // namespace

std::string_view deliveryStateName(DeliveryState state) {
  return kDeliveryStateNames.at(static_cast<std::size_t>(state));
}

std::optional<DeliveryState> parseDeliveryState(std::string_view name) {
  for (std::size_t i = 0; i < kDeliveryStateNames.size(); ++i) {
    if (kDeliveryStateNames[i] == name) return static_cast<DeliveryState>(i);
  }
  return std::nullopt;
}

void queueJobEvent(Connection& db, std::int64_t job_id, std::string_view type) {
  const std::string url = "COALESCE(s.callback_url, t.callback_url)";
  Statement(db, kInsertSelect + url + ", CAST(" + jsonObject(db) +
                    "('job_id', j.id, 'scan_id', j.scan_id, 'tower', t.name, 'segment', g.name, "
                    "'state', j.state, 'error', j.error, 'finished_at', j.finished_at) AS TEXT), "
                    "t.name, 'pending', " +
                    now(db) + ", " + now(db) +
                    " FROM jobs j JOIN scans s ON s.id = j.scan_id JOIN segments g ON g.id = "
                    "s.segment_id JOIN towers t ON t.id = g.tower_id WHERE j.id = ?3 AND " +
                    url + " IS NOT NULL")
      .bind(1, newDeliveryId())
      .bind(2, type)
      .bind(3, job_id)
      .run();
}

void queueCheckEvent(Connection& db, std::int64_t check_id) {
  const std::string url = "COALESCE(t.callback_url, su.callback_url, sl.callback_url)";
  Statement(db, kInsertSelect + url + ", CAST(" + jsonObject(db) +
                    "('check_id', c.id, 'tower', t.name, 'upper_scan', c.upper_scan, "
                    "'upper_segment', gu.name, 'lower_scan', c.lower_scan, 'lower_segment', "
                    "gl.name, 'automatic', " +
                    jsonFlag(db, "c.automatic") +
                    ", 'state', c.state) AS TEXT), t.name, 'pending', " + now(db) + ", " + now(db) +
                    " FROM assembly_checks c JOIN scans su ON su.id = c.upper_scan JOIN segments "
                    "gu ON gu.id = su.segment_id JOIN towers t ON t.id = gu.tower_id JOIN scans "
                    "sl ON sl.id = c.lower_scan JOIN segments gl ON gl.id = sl.segment_id "
                    "WHERE c.id = ?3 AND " +
                    url + " IS NOT NULL")
      .bind(1, newDeliveryId())
      .bind(2, "check.created")
      .bind(3, check_id)
      .run();
}

void Store::setTowerCallback(const std::string& tower, const std::optional<std::string>& url) {
  with([&](Connection& db) {
    Statement(db, std::string("INSERT INTO towers (name, created_at, callback_url) VALUES (?, ") +
                      now(db) +
                      ", ?) ON CONFLICT (name) DO UPDATE SET callback_url = "
                      "excluded.callback_url")
        .bind(1, tower)
        .bind(2, url)
        .run();
  });
}

std::optional<std::string> Store::towerCallback(const std::string& tower) {
  return with([&](Connection& db) -> std::optional<std::string> {
    Statement s(db, "SELECT callback_url FROM towers WHERE name = ?");
    s.bind(1, tower);
    return s.step() ? s.optionalText(0) : std::nullopt;
  });
}

bool Store::setTowerVerdict(const std::string& tower, const std::string& verdict,
                            const VerdictData& data) {
  return with([&](Connection& db) {
    Transaction tx(db);
    Statement s(db,
                "SELECT verdict, callback_url FROM towers WHERE name = ?" + lockRows(db, false));
    s.bind(1, tower);
    if (!s.step()) return false;
    const std::optional<std::string> previous = s.optionalText(0);
    const std::optional<std::string> url = s.optionalText(1);
    if (previous == verdict) return false;
    Statement(db, "UPDATE towers SET verdict = ? WHERE name = ?")
        .bind(1, verdict)
        .bind(2, tower)
        .run();
    if (url) {
      Statement(db, std::string("INSERT INTO webhook_deliveries (delivery_id, event_type, url, "
                                "data_json, tower, state, next_attempt_at, created_at) VALUES "
                                "(?, 'tower.verdict_changed', ?, ?, ?, 'pending', ") +
                        now(db) + ", " + now(db) + ")")
          .bind(1, newDeliveryId())
          .bind(2, *url)
          .bind(3, data(previous))
          .bind(4, tower)
          .run();
    }
    tx.commit();
    return true;
  });
}

std::optional<WebhookDeliveryRow> Store::claimWebhookDelivery(const std::string& now_text,
                                                              const std::string& lease_until) {
  return with([&](Connection& db) -> std::optional<WebhookDeliveryRow> {
    Statement s(db,
                "UPDATE webhook_deliveries SET state = 'delivering', attempts = attempts + 1, "
                "claimed_until = ?2 WHERE id = (SELECT d.id FROM webhook_deliveries d WHERE "
                "((d.state = 'pending' AND d.next_attempt_at <= ?1) OR (d.state = 'delivering' "
                "AND d.claimed_until <= ?1)) AND NOT EXISTS (SELECT 1 FROM webhook_deliveries o "
                "WHERE o.url = d.url AND o.id < d.id AND o.state IN ('pending', 'delivering')) "
                "ORDER BY d.id LIMIT 1" +
                    lockRows(db, true) + ") RETURNING " + kDeliveryColumns);
    s.bind(1, now_text).bind(2, lease_until);
    if (!s.step()) return std::nullopt;
    WebhookDeliveryRow row = toDeliveryRow(s);
    s.run();
    return row;
  });
}

bool Store::finishWebhookDelivery(const WebhookDeliveryRow& claimed,
                                  const WebhookOutcome& outcome) {
  return with([&](Connection& db) {
    const bool done = outcome.state != DeliveryState::Pending;
    Statement(db, std::string("UPDATE webhook_deliveries SET state = ?1, next_attempt_at = ?2, "
                              "claimed_until = NULL, last_status = ?3, last_error = ?4, "
                              "finished_at = ") +
                      (done ? now(db) : "NULL") +
                      " WHERE id = ?5 AND state = 'delivering' AND attempts = ?6")
        .bind(1, deliveryStateName(outcome.state))
        .bind(2,
              outcome.next_attempt_at.empty() ? claimed.next_attempt_at : outcome.next_attempt_at)
        .bind(3, outcome.status)
        .bind(4, outcome.error)
        .bind(5, claimed.id)
        .bind(6, claimed.attempts)
        .run();
    return db.changes() == 1;
  });
}

std::vector<WebhookDeliveryRow> Store::webhookDeliveriesPage(std::optional<DeliveryState> state,
                                                             Id after, std::int64_t limit) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT " + kDeliveryColumns +
                        " FROM webhook_deliveries WHERE id > ?1 AND (CAST(?2 AS TEXT) IS NULL OR "
                        "state = ?2) ORDER BY id LIMIT ?3");
    s.bind(1, after);
    if (state) {
      s.bind(2, deliveryStateName(*state));
    } else {
      s.bindNull(2);
    }
    s.bind(3, limit);
    std::vector<WebhookDeliveryRow> rows;
    while (s.step()) rows.push_back(toDeliveryRow(s));
    return rows;
  });
}

}  // namespace towerscan::storage
