// The filtered, cursor-paged listings (Store::scansPage, jobsPage, checksPage), apart from
// Store.cpp (which is near the size limit). Each selects one page of ids with its filters
// bound, then reads the rows by id through the single-row getters, so each row type keeps
// its one mapping in Store.cpp.
#include "storage/Dialect.h"
#include "storage/Store.h"
#include "storage/StoreSql.h"

namespace towerscan::storage {
namespace {

std::optional<std::int64_t> flag(std::optional<bool> value) {
  if (!value) return std::nullopt;
  return *value ? 1 : 0;
}

// The stored name of an optional state (jobStateName, checkStateName), or none.
template <typename State, typename Name>
std::optional<std::string_view> nameOf(const std::optional<State>& state, Name name) {
  if (!state) return std::nullopt;
  return name(*state);
}

// "(parameter n is null, or `condition`)". The cast gives PostgreSQL the parameter's type,
// which it cannot infer from IS NULL alone; SQLite takes it as a no-op.
std::string whenSet(int n, const char* type, const std::string& condition) {
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on `"literal" + string`.
  std::string out = "(CAST(?";
  out.append(std::to_string(n)).append(" AS ").append(type).append(") IS NULL OR ");
  return out.append(condition).append(")");
}

// A condition as 1, 0 or null, which compares alike with a bound flag on both backends
// (PostgreSQL does not compare a boolean with an integer).
std::string asFlag(const std::string& condition) {
  std::string out = "CASE WHEN ";
  out.append(condition).append(" THEN 1 WHEN NOT ").append(condition);
  return out.append(" THEN 0 END");
}

std::vector<Id> ids(Statement& s) {
  std::vector<Id> out;
  while (s.step()) out.push_back(s.integer(0));
  return out;
}

}  // namespace

std::vector<ScanRow> Store::scansPage(const ScanFilter& filter, Id after, std::int64_t limit) {
  const std::vector<Id> page = with([&](Connection& db) {
    Statement s(db,
                "SELECT s.id FROM scans s JOIN segments g ON g.id = s.segment_id "
                "JOIN towers t ON t.id = g.tower_id "
                "WHERE s.id > ?1 AND " +
                    whenSet(2, "TEXT", "t.name = ?2") + " AND " +
                    whenSet(3, "TEXT", "g.name = ?3") + " AND " +
                    whenSet(4, "TEXT",
                            "(SELECT j.state FROM jobs j WHERE j.scan_id = s.id "
                            "ORDER BY j.id DESC LIMIT 1) = ?4") +
                    " AND " +
                    whenSet(5, "INTEGER",
                            asFlag("s.id = (SELECT MAX(x.id) FROM scans x "
                                   "WHERE x.segment_id = s.segment_id)") +
                                " = ?5") +
                    " ORDER BY s.id LIMIT ?6");
    s.bind(1, after).bind(2, filter.tower).bind(3, filter.segment);
    s.bind(4, nameOf(filter.state, jobStateName)).bind(5, flag(filter.current)).bind(6, limit);
    return ids(s);
  });
  std::vector<ScanRow> rows;
  for (const Id id : page) {
    if (auto row = scan(id)) rows.push_back(std::move(*row));  // unless deleted meanwhile
  }
  return rows;
}

std::vector<JobRow> Store::jobsPage(std::optional<JobState> state, std::optional<Id> scan_id,
                                    Id after, std::int64_t limit) {
  const std::vector<Id> page = with([&](Connection& db) {
    Statement s(db, "SELECT id FROM jobs WHERE id > ?1 AND " + whenSet(2, "TEXT", "state = ?2") +
                        " AND " + whenSet(3, "BIGINT", "scan_id = ?3") + " ORDER BY id LIMIT ?4");
    s.bind(1, after).bind(2, nameOf(state, jobStateName)).bind(3, scan_id).bind(4, limit);
    return ids(s);
  });
  std::vector<JobRow> rows;
  for (const Id id : page) {
    if (auto row = job(id)) rows.push_back(std::move(*row));
  }
  return rows;
}

std::int64_t Store::countJobs(std::optional<JobState> state, std::optional<Id> scan_id) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT COUNT(*) FROM jobs WHERE " + whenSet(1, "TEXT", "state = ?1") +
                        " AND " + whenSet(2, "BIGINT", "scan_id = ?2"));
    s.bind(1, nameOf(state, jobStateName)).bind(2, scan_id);
    s.step();
    return s.integer(0);
  });
}

std::vector<CheckRow> Store::checksPage(const CheckFilter& filter, Id after, std::int64_t limit) {
  const std::vector<Id> page = with([&](Connection& db) {
    Statement s(
        db,
        "SELECT c.id FROM assembly_checks c "
        "JOIN scans su ON su.id = c.upper_scan JOIN segments gu ON gu.id = su.segment_id "
        "JOIN towers t ON t.id = gu.tower_id "
        "JOIN scans sl ON sl.id = c.lower_scan JOIN segments gl ON gl.id = sl.segment_id "
        "WHERE c.id > ?1 AND " +
            whenSet(2, "TEXT", "t.name = ?2") + " AND " +
            whenSet(3, "TEXT", "gu.name = ?3 OR gl.name = ?3") + " AND " +
            whenSet(4, "BIGINT", "c.upper_scan = ?4 OR c.lower_scan = ?4") + " AND " +
            whenSet(5, "TEXT", "c.state = ?5") + " AND " +
            whenSet(6, "INTEGER", asFlag(std::string(kCheckCurrentSql)) + " = ?6") + " AND " +
            whenSet(7, "INTEGER",
                    asFlag(jsonBoolean(db, "c.report_json", "within_tolerance")) + " = ?7") +
            " ORDER BY c.id LIMIT ?8");
    s.bind(1, after).bind(2, filter.tower).bind(3, filter.segment).bind(4, filter.scan_id);
    s.bind(5, nameOf(filter.state, checkStateName))
        .bind(6, flag(filter.current))
        .bind(7, flag(filter.within_tolerance))
        .bind(8, limit);
    return ids(s);
  });
  std::vector<CheckRow> rows;
  for (const Id id : page) {
    if (auto row = check(id)) rows.push_back(std::move(*row));
  }
  return rows;
}

}  // namespace towerscan::storage
