#include "storage/Store.h"

#include "storage/Dialect.h"
#include "storage/PostgresDatabase.h"
#include "storage/ScanFiles.h"
#include "storage/StoreSql.h"
#include "storage/WebhookOutbox.h"

#include <array>
#include <cstring>
#include <tuple>

namespace towerscan::storage {
namespace {

constexpr std::array<std::string_view, 5> kStateNames = {"queued", "running", "succeeded", "failed",
                                                         "cancelled"};
constexpr std::array<std::string_view, 3> kCheckStateNames = {"pending", "succeeded", "failed"};

const std::string kScanColumns =
    "s.id, s.segment_id, t.name, g.name, g.\"order\", s.units, s.format, s.file_path, "
    "s.original_name, s.size_bytes, s.sha256, s.created_at, s.register_method, "
    "s.design_x, s.callback_url FROM scans s JOIN segments g ON g.id = s.segment_id "
    "JOIN towers t ON t.id = g.tower_id ";

ScanRow toScanRow(const Statement& s) {
  ScanRow r;
  r.id = s.integer(0);
  r.segment_id = s.integer(1);
  r.tower = s.text(2);
  r.segment = s.text(3);
  r.order = s.optionalInteger(4);
  r.units = s.text(5);
  r.format = s.text(6);
  r.file_path = s.text(7);
  r.original_name = s.optionalText(8);
  r.size_bytes = s.integer(9);
  r.sha256 = s.text(10);
  r.register_method = s.text(12);
  r.created_at = s.text(11);
  r.design_x = s.optionalText(13);
  r.callback_url = s.optionalText(14);
  return r;
}

// A check is current while each of its scans is the newest of its segment.
const std::string kCheckColumns =
    "c.id, c.upper_scan, c.lower_scan, c.tolerance_mm, c.state, c.error, c.report_json, "
    "c.automatic, c.created_at, c.finished_at, " +
    std::string(kCheckCurrentSql) + ", c.mode, c.rule, c.contact_gap_mm FROM assembly_checks c ";

CheckRow toCheckRow(const Statement& s) {
  CheckRow r;
  r.id = s.integer(0);
  r.upper_scan = s.integer(1);
  r.lower_scan = s.integer(2);
  r.tolerance_mm = s.real(3);
  r.state = parseCheckState(s.text(4)).value_or(CheckState::Failed);
  r.error = s.optionalText(5);
  r.report_json = s.optionalText(6);
  r.automatic = s.integer(7) != 0;
  r.created_at = s.text(8);
  r.finished_at = s.optionalText(9);
  r.current = s.integer(10) != 0;
  r.mode = s.text(11);
  r.rule = s.text(12);
  r.contact_gap_mm = s.real(13);
  return r;
}

constexpr std::string_view kTowerColumns =
    "SELECT t.id, t.name, t.created_at, "
    "(SELECT COUNT(*) FROM segments g WHERE g.tower_id = t.id), t.tolerance_mm, "
    "t.verticality_ratio, t.verticality_mm, t.corner_step_mm, t.min_contact_ratio, "
    "t.max_shim_mm FROM towers t ";

TowerRow towerRow(const Statement& s) {
  TowerRow row{s.integer(0), s.text(1), s.text(2), s.integer(3), std::nullopt};
  const auto real = [&](int column) {
    return s.isNull(column) ? std::nullopt : std::optional<double>(s.real(column));
  };
  row.tolerance_mm = real(4);
  row.erection = {real(5), real(6), real(7), real(8), real(9)};
  return row;
}

TowerRow towerById(Connection& db, Id id) {
  Statement s(db, std::string(kTowerColumns) + "WHERE t.id = ?");
  s.bind(1, id);
  s.step();
  return towerRow(s);
}

Id upsertTower(Connection& db, const std::string& name) {
  Statement(db, std::string("INSERT INTO towers (name, created_at) VALUES (?, ") + now(db) +
                    ") ON CONFLICT (name) DO NOTHING")
      .bind(1, name)
      .run();
  Statement s(db, "SELECT id FROM towers WHERE name = ?");
  s.bind(1, name);
  s.step();
  return s.integer(0);
}

Id upsertSegment(Connection& db, Id tower_id, const std::string& name,
                 std::optional<std::int64_t> order) {
  // A later upload that names the order sets it; one that omits it keeps the old one.
  Statement(db, std::string("INSERT INTO segments (tower_id, name, \"order\", created_at) "
                            "VALUES (?, ?, ?, ") +
                    now(db) +
                    ") ON CONFLICT (tower_id, name) DO UPDATE SET "
                    "\"order\" = COALESCE(excluded.\"order\", segments.\"order\")")
      .bind(1, tower_id)
      .bind(2, name)
      .bind(3, order)
      .run();
  Statement s(db, "SELECT id FROM segments WHERE tower_id = ? AND name = ?");
  s.bind(1, tower_id).bind(2, name);
  s.step();
  return s.integer(0);
}

// The id an INSERT … RETURNING id gives.
Id insertedId(Statement& s) {
  if (!s.step()) throw DbError("insert returned no id", DbError::Kind::Other);
  const Id id = s.integer(0);
  s.run();
  return id;
}

/// The enumerator whose name (by position in `names`) is `name`.
template <typename State, std::size_t N>
std::optional<State> stateNamed(const std::array<std::string_view, N>& names,
                                std::string_view name) {
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i] == name) return static_cast<State>(i);
  }
  return std::nullopt;
}

}  // namespace

std::string_view jobStateName(JobState state) {
  return kStateNames[static_cast<int>(state)];
}

std::optional<JobState> parseJobState(std::string_view name) {
  return stateNamed<JobState>(kStateNames, name);
}

std::string_view checkStateName(CheckState state) {
  return kCheckStateNames[static_cast<int>(state)];
}

std::optional<CheckState> parseCheckState(std::string_view name) {
  return stateNamed<CheckState>(kCheckStateNames, name);
}

Store::Lease::Lease(Store& s) : store(s) {
  {
    std::lock_guard lock(s.mutex_);
    if (!s.idle_.empty()) {
      db = std::move(s.idle_.back());
      s.idle_.pop_back();
      return;
    }
  }
  db = s.connect_();
}

Store::Lease::~Lease() {
  // A connection lost, or left in a transaction by a failure, is not reused.
  if (!db->healthy()) return;
  std::lock_guard lock(store.mutex_);
  store.idle_.push_back(std::move(db));
}

Store::Store(std::filesystem::path db_path, Durability durability)
    : Store([path = std::move(db_path), durability] {
        return std::make_unique<Database>(path.string(), durability);
      }) {}

Store::Store(Connector connect) : connect_(std::move(connect)) {
  with([](Connection& db) { return db.migrate(); });
}

Store::~Store() = default;

namespace {

// The first scan under an idempotency key, with its job (a scan has the one job its
// upload queued).
std::optional<ScanCreation> findKey(Connection& db, const std::string& key, std::string* sha256) {
  Statement s(db,
              "SELECT s.id, j.id, s.sha256 FROM scans s JOIN jobs j ON j.scan_id = s.id "
              "WHERE s.idempotency_key = ? ORDER BY j.id LIMIT 1");
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  if (sha256) *sha256 = s.text(2);
  return ScanCreation{ScanCreation::Outcome::Replayed, s.integer(0), s.integer(1)};
}

// Places a received file under a key and returns the key.
std::string place(UploadFile& file, std::string key) {
  file.place(key);
  return key;
}

}  // namespace

ScanCreation Store::createScan(const NewScan& scan, const ReceivedFiles& files) {
  const ScanCreation creation = with([&](Connection& db) {
    Transaction tx(db);
    // Inside the write transaction: of two uploads under one key, the second sees the first.
    if (scan.idempotency_key) {
      std::string first_sha256;
      if (auto first = findKey(db, *scan.idempotency_key, &first_sha256)) {
        if (first_sha256 != scan.sha256) first->outcome = ScanCreation::Outcome::Conflict;
        return *first;
      }
    }
    const Id tower_id = upsertTower(db, scan.tower);
    const Id segment_id = upsertSegment(db, tower_id, scan.segment, scan.order);
    const Id scan_id = insertedId(
        Statement(db, std::string("INSERT INTO scans (segment_id, units, format, file_path, "
                                  "original_name, size_bytes, sha256, idempotency_key, "
                                  "register_method, design_x, callback_url, created_at) "
                                  "VALUES (?, ?, ?, '', ?, ?, ?, ?, ?, ?, ?, ") +
                          now(db) + ") RETURNING id")
            .bind(1, segment_id)
            .bind(2, scan.units)
            .bind(3, scan.format)
            .bind(4, scan.original_name)
            .bind(5, scan.size_bytes)
            .bind(6, scan.sha256)
            .bind(7, scan.idempotency_key)
            .bind(8, scan.register_method)
            .bind(9, scan.design_x)
            .bind(10, scan.callback_url));
    const Id job_id = insertedId(Statement(db, std::string("INSERT INTO jobs (scan_id, state, "
                                                           "created_at, updated_at) VALUES (?, "
                                                           "'queued', ") +
                                                   now(db) + ", " + now(db) + ") RETURNING id")
                                     .bind(1, scan_id));
    Statement(db, "UPDATE scans SET file_path = ? WHERE id = ?")
        .bind(1, place(*files.scan, scanKey(scan_id, scan.format)))
        .bind(2, scan_id)
        .run();
    for (StationFileRow row : files.stations) {
      if (row.index == 1) {
        row.path = scanKey(scan_id, row.format);
      } else {
        // Station N's file is <id>.sN.<format> (appended: GCC 12 flags "s" + string).
        std::string extension(1, 's');
        extension += std::to_string(row.index);
        extension += '.';
        extension += row.format;
        row.path = place(*files.station_files.at(static_cast<std::size_t>(row.index - 2)),
                         scanKey(scan_id, extension));
      }
      Statement(db,
                "INSERT INTO station_files (scan_id, idx, path, format, original_name, "
                "size_bytes, sha256, transform_json) VALUES (?, ?, ?, ?, ?, ?, ?, ?)")
          .bind(1, scan_id)
          .bind(2, row.index)
          .bind(3, row.path)
          .bind(4, row.format)
          .bind(5, row.original_name)
          .bind(6, row.size_bytes)
          .bind(7, row.sha256)
          .bind(8, row.transform ? std::optional(transformColumn(*row.transform)) : std::nullopt)
          .run();
    }
    tx.commit();
    return ScanCreation{ScanCreation::Outcome::Created, scan_id, job_id};
  });
  if (creation.outcome == ScanCreation::Outcome::Created) {
    files.scan->keep();
    for (UploadFile* file : files.station_files) file->keep();
  }
  return creation;
}

std::optional<ScanCreation> Store::scanForKey(const std::string& key) {
  return with([&](Connection& db) { return findKey(db, key, nullptr); });
}

std::optional<ScanRow> Store::scan(Id id) {
  return with([&](Connection& db) -> std::optional<ScanRow> {
    Statement s(db, "SELECT " + kScanColumns + "WHERE s.id = ?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return toScanRow(s);
  });
}

std::vector<ScanRow> Store::scansOfSegment(Id segment_id) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT " + kScanColumns + "WHERE s.segment_id = ? ORDER BY s.id");
    s.bind(1, segment_id);
    std::vector<ScanRow> rows;
    while (s.step()) rows.push_back(toScanRow(s));
    return rows;
  });
}

std::vector<StationFileRow> Store::stationFiles(Id scan_id) {
  return with([&](Connection& db) {
    Statement s(db,
                "SELECT idx, path, format, original_name, size_bytes, sha256, transform_json "
                "FROM station_files WHERE scan_id = ? ORDER BY idx");
    s.bind(1, scan_id);
    std::vector<StationFileRow> rows;
    while (s.step()) {
      StationFileRow r;
      r.index = s.integer(0);
      r.path = s.text(1);
      r.format = s.text(2);
      r.original_name = s.optionalText(3);
      r.size_bytes = s.integer(4);
      r.sha256 = s.text(5);
      if (const auto transform = s.optionalText(6)) r.transform = transformFromColumn(*transform);
      rows.push_back(std::move(r));
    }
    return rows;
  });
}

int Store::removeOrphanScanFiles(const FileStore& files) {
  return with([&](Connection& db) {
    // Under the write lock no createScan lies between placing its file and committing its
    // row, which another node's sweep would otherwise take for an orphan.
    Transaction tx(db);
    Statement s(db, "SELECT id FROM scans");
    std::vector<Id> ids;
    while (s.step()) ids.push_back(s.integer(0));
    const int removed = removeOrphanScans(files, ids);
    tx.commit();
    return removed;
  });
}

int Store::relativizeFilePaths() {
  return with([&](Connection& db) {
    Transaction tx(db);
    int changed = 0;
    for (const auto& [table, column] :
         {std::pair{"scans", "file_path"}, std::pair{"station_files", "path"}}) {
      // Keyed by the old path: the new one is a function of it.
      std::vector<std::string> old_paths;
      Statement s(db, std::string("SELECT DISTINCT ") + column + " FROM " + table + " WHERE " +
                          column + " NOT LIKE 'scans/%'");
      while (s.step()) old_paths.push_back(s.text(0));
      for (const std::string& old_path : old_paths) {
        Statement(
            db, std::string("UPDATE ") + table + " SET " + column + " = ? WHERE " + column + " = ?")
            .bind(1, "scans/" + std::filesystem::path(old_path).filename().string())
            .bind(2, old_path)
            .run();
        changed += db.changes();
      }
    }
    tx.commit();
    return changed;
  });
}

std::vector<TowerRow> Store::towers() {
  return with([&](Connection& db) {
    Statement s(db, std::string(kTowerColumns) + "ORDER BY t.name");
    std::vector<TowerRow> rows;
    while (s.step()) rows.push_back(towerRow(s));
    return rows;
  });
}

std::optional<TowerRow> Store::tower(const std::string& name) {
  return with([&](Connection& db) -> std::optional<TowerRow> {
    Statement s(db, std::string(kTowerColumns) + "WHERE t.name = ?");
    s.bind(1, name);
    if (!s.step()) return std::nullopt;
    return towerRow(s);
  });
}

TowerRow Store::setTowerTolerance(const std::string& name, std::optional<double> tolerance_mm) {
  return with([&](Connection& db) {
    Transaction tx(db);
    const Id id = upsertTower(db, name);
    Statement(db, "UPDATE towers SET tolerance_mm = ? WHERE id = ?")
        .bind(1, tolerance_mm)
        .bind(2, id)
        .run();
    TowerRow row = towerById(db, id);
    tx.commit();
    return row;
  });
}

TowerRow Store::setTowerErection(const std::string& name, const TowerErectionRow& erection) {
  return with([&](Connection& db) {
    Transaction tx(db);
    const Id id = upsertTower(db, name);
    Statement(db,
              "UPDATE towers SET verticality_ratio = ?, verticality_mm = ?, corner_step_mm = ?, "
              "min_contact_ratio = ?, max_shim_mm = ? WHERE id = ?")
        .bind(1, erection.verticality_ratio)
        .bind(2, erection.verticality_mm)
        .bind(3, erection.corner_step_mm)
        .bind(4, erection.min_contact_ratio)
        .bind(5, erection.max_shim_mm)
        .bind(6, id)
        .run();
    TowerRow row = towerById(db, id);
    tx.commit();
    return row;
  });
}

std::vector<SegmentRow> Store::segments(Id tower_id) {
  return with([&](Connection& db) {
    Statement s(db,
                "SELECT id, tower_id, name, \"order\", created_at FROM segments "
                "WHERE tower_id = ? ORDER BY \"order\" IS NULL, \"order\", name");
    s.bind(1, tower_id);
    std::vector<SegmentRow> rows;
    while (s.step()) {
      rows.push_back({s.integer(0), s.integer(1), s.text(2), s.optionalInteger(3), s.text(4)});
    }
    return rows;
  });
}

std::optional<std::string> Store::analysis(Id scan_id) {
  return with([&](Connection& db) -> std::optional<std::string> {
    Statement s(db, "SELECT analysis_json FROM face_analyses WHERE scan_id = ?");
    s.bind(1, scan_id);
    if (!s.step()) return std::nullopt;
    return s.text(0);
  });
}

void Store::putFaceSamples(Id scan_id, std::span<const float> upper_xy,
                           std::span<const float> lower_xy) {
  with([&](Connection& db) {
    Transaction tx(db);
    Statement(db, "DELETE FROM face_samples WHERE scan_id = ?").bind(1, scan_id).run();
    for (const auto& [side, xy] : {std::pair{"upper", upper_xy}, std::pair{"lower", lower_xy}}) {
      if (xy.empty()) continue;
      Statement(db, "INSERT INTO face_samples (scan_id, side, xy) VALUES (?, ?, ?)")
          .bind(1, scan_id)
          .bind(2, side)
          .bindBlob(3, {reinterpret_cast<const char*>(xy.data()), xy.size_bytes()})
          .run();
    }
    tx.commit();
  });
}

std::optional<std::vector<float>> Store::faceSample(Id scan_id, const std::string& side) {
  return with([&](Connection& db) -> std::optional<std::vector<float>> {
    Statement s(db, "SELECT xy FROM face_samples WHERE scan_id = ? AND side = ?");
    s.bind(1, scan_id).bind(2, side);
    if (!s.step()) return std::nullopt;
    const std::string bytes = s.blob(0);
    std::vector<float> xy(bytes.size() / sizeof(float));
    std::memcpy(xy.data(), bytes.data(), xy.size() * sizeof(float));
    return xy;
  });
}

std::vector<std::pair<Id, Id>> Store::adjacentPairs(Id scan_id) {
  return with([&](Connection& db) {
    // For each neighbour segment (the next order below and above among the tower's segments
    // with a scan: orders 10, 20, 30 pair as well as 13, 14), its newest analysed scan.
    const std::string scanned =
        "m.tower_id = g.tower_id AND EXISTS (SELECT 1 FROM scans y WHERE y.segment_id = m.id)";
    Statement s(db,
                "SELECT n.\"order\" - g.\"order\", "
                "(SELECT MAX(a.scan_id) FROM face_analyses a JOIN scans x ON x.id = a.scan_id "
                " WHERE x.segment_id = n.id) "
                "FROM scans s JOIN segments g ON g.id = s.segment_id "
                "JOIN segments n ON n.tower_id = g.tower_id AND ("
                "n.\"order\" = (SELECT MAX(m.\"order\") FROM segments m WHERE " +
                    scanned +
                    " AND m.\"order\" < g.\"order\") OR "
                    "n.\"order\" = (SELECT MIN(m.\"order\") FROM segments m WHERE " +
                    scanned +
                    " AND m.\"order\" > g.\"order\")) "
                    "WHERE s.id = ? ORDER BY n.\"order\"");
    s.bind(1, scan_id);
    std::vector<std::pair<Id, Id>> pairs;
    while (s.step()) {
      if (s.isNull(1)) continue;
      const Id other = s.integer(1);
      if (s.integer(0) < 0) {
        pairs.emplace_back(other, scan_id);
      } else {
        pairs.emplace_back(scan_id, other);
      }
    }
    return pairs;
  });
}

Id Store::createCheck(Id upper_scan, Id lower_scan, double tolerance_mm, bool automatic,
                      const CheckSettings& settings) {
  return with([&](Connection& db) {
    Transaction tx(db);
    // Two workers finishing adjacent scans at once both find the pair unchecked.
    if (automatic) {
      Statement s(db,
                  "SELECT id FROM assembly_checks WHERE upper_scan = ? AND lower_scan = ? "
                  "ORDER BY id LIMIT 1");
      s.bind(1, upper_scan).bind(2, lower_scan);
      if (s.step()) return s.integer(0);
    }
    const Id id = insertedId(
        Statement(db, std::string("INSERT INTO assembly_checks (upper_scan, lower_scan, "
                                  "tolerance_mm, state, automatic, mode, rule, contact_gap_mm, "
                                  "created_at) VALUES (?, ?, ?, 'pending', ?, ?, ?, ?, ") +
                          now(db) + ") RETURNING id")
            .bind(1, upper_scan)
            .bind(2, lower_scan)
            .bind(3, tolerance_mm)
            .bind(4, automatic ? 1 : 0)
            .bind(5, settings.mode)
            .bind(6, settings.rule)
            .bind(7, settings.contact_gap_mm));
    queueCheckEvent(db, id);
    tx.commit();
    return id;
  });
}

bool Store::checkExists(Id upper_scan, Id lower_scan) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT 1 FROM assembly_checks WHERE upper_scan = ? AND lower_scan = ?");
    s.bind(1, upper_scan).bind(2, lower_scan);
    return s.step();
  });
}

std::optional<CheckRow> Store::check(Id id) {
  return with([&](Connection& db) -> std::optional<CheckRow> {
    Statement s(db, "SELECT " + kCheckColumns + "WHERE c.id = ?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return toCheckRow(s);
  });
}

std::vector<CheckRow> Store::checksOfTower(Id tower_id) {
  return with([&](Connection& db) {
    Statement s(db,
                "SELECT " + kCheckColumns +
                    "JOIN scans s ON s.id = c.upper_scan JOIN segments g ON g.id = s.segment_id "
                    "WHERE g.tower_id = ? ORDER BY c.id");
    s.bind(1, tower_id);
    std::vector<CheckRow> rows;
    while (s.step()) rows.push_back(toCheckRow(s));
    return rows;
  });
}

std::vector<CheckRow> Store::unfinishedChecks(Id scan_id) {
  return with([&](Connection& db) {
    Statement s(db, "SELECT " + kCheckColumns +
                        "WHERE c.state != 'succeeded' AND (c.upper_scan = ?1 OR c.lower_scan = ?1) "
                        "ORDER BY c.id");
    s.bind(1, scan_id);
    std::vector<CheckRow> rows;
    while (s.step()) rows.push_back(toCheckRow(s));
    return rows;
  });
}

void Store::finishCheck(Id id, const std::string& report_json) {
  with([&](Connection& db) {
    Statement(db, std::string("UPDATE assembly_checks SET state = 'succeeded', error = NULL, "
                              "report_json = ?, finished_at = ") +
                      now(db) + " WHERE id = ?")
        .bind(1, report_json)
        .bind(2, id)
        .run();
  });
}

void Store::failCheck(Id id, const std::string& error) {
  with([&](Connection& db) {
    Statement(db, std::string("UPDATE assembly_checks SET state = 'failed', error = ?, "
                              "finished_at = ") +
                      now(db) + " WHERE id = ?")
        .bind(1, error)
        .bind(2, id)
        .run();
  });
}

bool Store::ping() {
  try {
    return with([](Connection& db) {
      Statement s(db, "SELECT 1");
      return s.step() && s.integer(0) == 1;
    });
  } catch (const DbError&) {
    return false;
  }
}

std::unique_ptr<Store> openStore(const std::string& database_url,
                                 const std::filesystem::path& sqlite_path) {
  if (database_url.empty()) return std::make_unique<Store>(sqlite_path);
  if (!isPostgresUrl(database_url)) {
    throw DbError("database URL: expected postgresql://…", DbError::Kind::Other);
  }
  return std::make_unique<Store>(
      Connector([database_url] { return std::make_unique<PostgresDatabase>(database_url); }));
}

}  // namespace towerscan::storage
