#pragma once
/// The service's records in SQLite (the embedded default) or PostgreSQL: towers, segments,
/// scans, the job queue, face analyses and assembly checks. Every query is a prepared
/// statement with bound values, written once for both backends.

#include "storage/Database.h"
#include "storage/TransformColumn.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace towerscan::storage {

using Id = std::int64_t;

enum class JobState { Queued, Running, Succeeded, Failed, Cancelled };
[[nodiscard]] std::string_view jobStateName(JobState state);
/// Parses "queued", "running", …; nullopt for anything else.
[[nodiscard]] std::optional<JobState> parseJobState(std::string_view name);

enum class CheckState { Pending, Succeeded, Failed };
/// "pending", "succeeded", "failed": the stored and reported names.
[[nodiscard]] std::string_view checkStateName(CheckState state);
/// Parses a name of checkStateName; nullopt for anything else.
[[nodiscard]] std::optional<CheckState> parseCheckState(std::string_view name);

/// What a tower's virtual erection is held to; each none: the server's default.
struct TowerErectionRow {
  std::optional<double> verticality_ratio;  ///< verticality H/n: n
  std::optional<double> verticality_mm;     ///< a fixed bound instead of H/n
  std::optional<double> corner_step_mm;
  std::optional<double> min_contact_ratio;
  std::optional<double> max_shim_mm;
};

struct TowerRow {
  Id id = 0;
  std::string name;
  std::string created_at;
  std::int64_t segments = 0;
  /// The tolerance of the tower's automatic checks, mm; none: the server's default.
  std::optional<double> tolerance_mm;
  TowerErectionRow erection = {};
};

struct SegmentRow {
  Id id = 0;
  Id tower_id = 0;
  std::string name;
  std::optional<std::int64_t> order;
  std::string created_at;
};

struct ScanRow {
  Id id = 0;
  Id segment_id = 0;
  std::string tower;
  std::string segment;
  std::optional<std::int64_t> order;
  std::string units;
  std::string format;
  std::string file_path;
  std::optional<std::string> original_name;
  std::int64_t size_bytes = 0;
  std::string sha256;
  std::string created_at;
  std::string register_method = "none";
  /// The orientation hint: the segment's design x direction in the scan frame, "x,y,z".
  std::optional<std::string> design_x = std::nullopt;
  /// Where this scan's job events are POSTed (NewScan::callback_url).
  std::optional<std::string> callback_url = std::nullopt;
};

struct JobRow {
  Id id = 0;
  Id scan_id = 0;
  JobState state = JobState::Queued;
  std::string stage;
  double progress = 0.0;
  std::optional<std::string> error;
  std::int64_t attempts = 0;
  bool cancel_requested = false;
  std::string created_at;
  std::optional<std::string> started_at;
  std::optional<std::string> finished_at;
  std::string updated_at;
  /// The lease's holder while running, "NODE/ATTEMPT": the token its end-state writes carry.
  std::optional<std::string> lease_owner;
};

/// How a node claims jobs (claimNextJob): its id, the lease it takes and the attempt limit.
struct JobClaim {
  /// The claiming process's id; unique per process, so its lapsed jobs are not its own.
  std::string node = "local";
  /// A lease lasts this long from its claim or last renewal, ms.
  std::int64_t lease_ms = 30000;
  /// A job whose lease lapsed after this many attempts fails instead of running again.
  std::int64_t max_attempts = 3;
};

/// What renewLease found.
enum class LeaseState { Held, CancelRequested, Lost };

struct CheckRow {
  Id id = 0;
  Id upper_scan = 0;
  Id lower_scan = 0;
  double tolerance_mm = 0.0;
  /// How N+1 is placed on N: "seated" or "site"; the in-plane rule; the contact gap, mm.
  std::string mode = "seated";
  std::string rule = "least_squares_corners";
  double contact_gap_mm = 0.5;
  CheckState state = CheckState::Pending;
  std::optional<std::string> error;
  std::optional<std::string> report_json;
  bool automatic = false;
  std::string created_at;
  std::optional<std::string> finished_at;
  /// Both scans are still the newest of their segments (a re-scan supersedes the check).
  bool current = true;
};

/// What deleteScan did.
struct ScanDeletion {
  enum class Outcome { Done, NotFound, JobRunning } outcome = Outcome::Done;
  /// The running job that refused the deletion.
  Id running_job = 0;
  std::int64_t jobs = 0;
  std::int64_t checks = 0;
  /// The scan's files (its own and its station files: their FileStore keys) to remove once
  /// the rows are gone.
  std::vector<std::string> files;
};

/// One station file of a multi-station scan.
struct StationFileRow {
  std::int64_t index = 1;  ///< 1-based; station 1 is the scan's own file
  std::string path;
  std::string format;
  std::optional<std::string> original_name;
  std::int64_t size_bytes = 0;
  std::string sha256;
  /// The client's 4×4 transform (row-major, the scan's units), if any.
  std::optional<Transform> transform;
};

/// A scan to record; the file is already complete on disk.
struct NewScan {
  std::string tower;
  std::string segment;
  std::optional<std::int64_t> order;
  std::string units;
  std::string format;
  std::optional<std::string> original_name;
  std::int64_t size_bytes = 0;
  std::string sha256;
  std::optional<std::string> idempotency_key;
  /// Station refinement the worker runs: "none" or "icp".
  std::string register_method = "none";
  /// The orientation hint, "x,y,z" (ScanRow::design_x).
  std::optional<std::string> design_x = std::nullopt;
  /// Where this scan's job events are POSTed (checked against the allow-list by the caller).
  std::optional<std::string> callback_url = std::nullopt;
};

/// How a check places N+1 on N (CheckRow's mode, rule, contact_gap_mm).
struct CheckSettings {
  std::string mode = "seated";
  std::string rule = "least_squares_corners";
  double contact_gap_mm = 0.5;
};

class FileStore;
class UploadFile;

/// The files of a new scan, complete (UploadFile::finish), that createScan places under
/// their keys.
struct ReceivedFiles {
  UploadFile* scan = nullptr;  ///< the scan's own file: station 1
  /// A multi-station upload's rows, station 1 first (paths are set by createScan); empty
  /// for a single file without a transform.
  std::vector<StationFileRow> stations;
  /// The files of stations 2, 3, …, in that order.
  std::vector<UploadFile*> station_files;
};

/// What createScan did. Under an idempotency key already used, nothing is stored and the
/// ids are the first upload's.
struct ScanCreation {
  enum class Outcome {
    Created,   ///< the scan, its stations and its queued job are recorded
    Replayed,  ///< the key names an earlier upload of the same file (SHA-256)
    Conflict,  ///< the key names an earlier upload of another file
  };
  Outcome outcome = Outcome::Created;
  Id scan_id = 0;
  Id job_id = 0;
};

/// The filters of the scan listing; an unset one matches every scan.
struct ScanFilter {
  std::optional<std::string> tower;
  std::optional<std::string> segment;
  /// The state of the scan's latest job.
  std::optional<JobState> state;
  /// The scan is (or is not) the newest of its segment.
  std::optional<bool> current;
};

/// The filters of the assembly-check listing; an unset one matches every check.
struct CheckFilter {
  std::optional<std::string> tower;
  /// Either scan's segment.
  std::optional<std::string> segment;
  /// Either scan.
  std::optional<Id> scan_id;
  std::optional<CheckState> state;
  std::optional<bool> current;
  /// The report's within_tolerance; a check without a report matches neither value.
  std::optional<bool> within_tolerance;
};

/// The state of a webhook delivery: waiting for its (next) attempt, claimed by a node that is
/// sending it, or done either way.
enum class DeliveryState { Pending, Delivering, Delivered, Failed };
/// "pending", "delivering", "delivered", "failed".
[[nodiscard]] std::string_view deliveryStateName(DeliveryState state);
[[nodiscard]] std::optional<DeliveryState> parseDeliveryState(std::string_view name);

/// One event in the webhook outbox, with its delivery's progress.
struct WebhookDeliveryRow {
  Id id = 0;
  /// Random, stable across retries: the receiver's key for deduplicating.
  std::string delivery_id;
  std::string type;  ///< "job.succeeded", "job.failed", "check.created", "tower.verdict_changed"
  std::string url;
  std::string data_json;  ///< the event's `data` object, as written with the state change
  std::optional<std::string> tower;
  DeliveryState state = DeliveryState::Pending;
  std::int64_t attempts = 0;  ///< attempts started, the claimed one included
  std::string next_attempt_at;
  std::optional<std::int64_t> last_status;
  std::optional<std::string> last_error;
  std::string created_at;
  std::optional<std::string> finished_at;
};

/// How an attempt ended: Delivered, Failed (for good) or Pending again at `next_attempt_at`.
struct WebhookOutcome {
  DeliveryState state = DeliveryState::Delivered;
  std::string next_attempt_at;
  std::optional<std::int64_t> status;
  std::optional<std::string> error;
};

/// Makes a tower.verdict_changed event's data from the previous verdict (none at the first).
using VerdictData = std::function<std::string(const std::optional<std::string>& previous)>;

/// What requestCancel / retryJob did.
enum class JobChange { Done, NotFound, WrongState };

/// Opens one more connection to the store's database.
using Connector = std::function<std::unique_ptr<Connection>()>;

/// Thread-safe: each call borrows a connection from a small pool, so readers never
/// wait for a writer's fsync (WAL), and writers queue on SQLite's busy timeout (on
/// PostgreSQL, on the write transactions' advisory lock).
class Store {
 public:
  /// Opens (creating) the SQLite database file and runs the migrations.
  explicit Store(std::filesystem::path db_path, Durability durability = Durability::Full);
  /// Connects with `connect` (the first connection runs the migrations).
  explicit Store(Connector connect);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// Runs `fn(Connection&)` on a pooled connection.
  template <typename Fn>
  auto with(Fn&& fn) {
    Lease lease(*this);
    return fn(*lease.db);
  }

  // Scans. Records the scan, its station rows and its queued job and places `files` under
  // their keys (scanKey) in one transaction, so a crash leaves either everything or nothing
  // (orphan files are swept at start); the placed files are then kept. Under an idempotency
  // key already used, the transaction stores nothing.
  [[nodiscard]] ScanCreation createScan(const NewScan& scan, const ReceivedFiles& files);
  /// The station files of a multi-station scan, by index; empty for a single-file scan.
  [[nodiscard]] std::vector<StationFileRow> stationFiles(Id scan_id);
  /// The scan and job of the first upload under `key`, as a Replayed outcome; nullopt for
  /// an unused key.
  [[nodiscard]] std::optional<ScanCreation> scanForKey(const std::string& key);
  [[nodiscard]] std::optional<ScanRow> scan(Id id);
  [[nodiscard]] std::vector<ScanRow> scansOfSegment(Id segment_id);
  /// Listings, one page each: at most `limit` rows with ids above `after`, by id.
  [[nodiscard]] std::vector<ScanRow> scansPage(const ScanFilter& filter, Id after,
                                               std::int64_t limit);
  /// Deletes the scan with its jobs, analysis, face samples, station files' rows and every
  /// check that uses it, in one transaction; refused while one of its jobs runs (cancel it
  /// first). The files are the caller's to remove (ScanDeletion::files); a crash before that
  /// leaves orphans that the start-up sweep removes.
  [[nodiscard]] ScanDeletion deleteScan(Id scan_id);
  /// At start: removes the stored scan files whose scan has no row (removeOrphanScans), with
  /// the rows read and the files removed under the write lock. Returns how many.
  int removeOrphanScanFiles(const FileStore& files);
  /// Rewrites stored file paths that are not yet "scans/<name>" (rows written before paths
  /// were relative to the data dir) to that form; returns how many rows changed.
  int relativizeFilePaths();

  [[nodiscard]] std::vector<TowerRow> towers();
  [[nodiscard]] std::optional<TowerRow> tower(const std::string& name);
  /// Sets the tolerance of the tower's automatic checks (none: back to the server's
  /// default), creating the tower if it does not exist yet. Returns its row.
  TowerRow setTowerTolerance(const std::string& name, std::optional<double> tolerance_mm);
  /// Replaces the tower's erection tolerances (each none: the server's default), creating the
  /// tower if it does not exist yet. Returns its row.
  TowerRow setTowerErection(const std::string& name, const TowerErectionRow& erection);
  [[nodiscard]] std::vector<SegmentRow> segments(Id tower_id);

  // Jobs.
  [[nodiscard]] std::optional<JobRow> job(Id id);
  [[nodiscard]] std::optional<JobRow> latestJobOfScan(Id scan_id);
  [[nodiscard]] std::vector<JobRow> jobs(std::optional<JobState> state, std::int64_t limit,
                                         std::int64_t offset);
  [[nodiscard]] std::int64_t countJobs(std::optional<JobState> state);
  [[nodiscard]] std::vector<JobRow> jobsPage(std::optional<JobState> state,
                                             std::optional<Id> scan_id, Id after,
                                             std::int64_t limit);
  [[nodiscard]] std::int64_t countJobs(std::optional<JobState> state, std::optional<Id> scan_id);
  /// Atomically takes the oldest job that is queued, or running with a lapsed lease below
  /// the attempt limit, marks it running with a new lease and counts the attempt.
  [[nodiscard]] std::optional<JobRow> claimNextJob(const JobClaim& claim = {});
  /// Ends the running jobs whose lease lapsed that may not run again: cancelled when a
  /// cancel was asked, else failed with the reason after `max_attempts` attempts. Returns them.
  std::vector<JobRow> expireLapsedJobs(std::int64_t max_attempts);
  /// Extends `holder`'s lease on the running job by `lease_ms` from now.
  LeaseState renewLease(Id job_id, const std::string& holder, std::int64_t lease_ms);
  /// Time until the first running job's lease lapses, ms (0 or less: lapsed); none running:
  /// nullopt.
  [[nodiscard]] std::optional<std::int64_t> msUntilNextLapse();
  /// Wakes the idle workers of every node (PostgreSQL's NOTIFY); SQLite: nothing. Never
  /// throws: a lost notification is found by the workers' fallback poll.
  void notifyJobQueued();
  // The writes below, given the lease's `holder`, change only a job still running under it
  // and return whether they did: a node that lost its lease writes nothing.
  bool updateProgress(Id job_id, const std::string& stage, double progress,
                      const std::string& holder = {});
  /// Records the analysis and marks the job succeeded, in one transaction.
  bool completeJob(Id job_id, Id scan_id, const std::string& analysis_json, bool has_upper,
                   bool has_lower, const std::string& holder = {});
  bool failJob(Id job_id, const std::string& error, const std::string& holder = {});
  /// Marks a job cancelled after its runner stopped on request.
  bool markCancelled(Id job_id, const std::string& holder = {});
  /// Puts a running job back in the queue (shutdown at a stage boundary).
  bool requeueJob(Id job_id, const std::string& holder = {});
  /// At start of a single node (SQLite): jobs left running by a dead process go back to
  /// the queue. Never with PostgreSQL, where other nodes' jobs run: lapsed leases are taken.
  int requeueRunningJobs();
  JobChange requestCancel(Id job_id);
  [[nodiscard]] bool cancelRequested(Id job_id);
  JobChange retryJob(Id job_id);

  // Analyses.
  [[nodiscard]] std::optional<std::string> analysis(Id scan_id);
  /// Replaces the scan's face samples (x, y pairs, plan frame, mm); an empty side keeps none.
  /// Stored before completeJob, so an analysed scan has the samples of its analysis.
  void putFaceSamples(Id scan_id, std::span<const float> upper_xy, std::span<const float> lower_xy);
  /// One face's sample (x, y pairs); nullopt when none is stored (e.g. analysed before v2).
  [[nodiscard]] std::optional<std::vector<float>> faceSample(Id scan_id, const std::string& side);
  /// Latest analysed scans of the segments next to `scan_id`'s by order, as
  /// (upper_scan, lower_scan) pairs: the lower order is segment N, whose upper face is used.
  [[nodiscard]] std::vector<std::pair<Id, Id>> adjacentPairs(Id scan_id);

  // Assembly checks.
  /// An automatic check of a pair that has a check already is not made again: that check's
  /// id is returned.
  Id createCheck(Id upper_scan, Id lower_scan, double tolerance_mm, bool automatic,
                 const CheckSettings& settings = {});
  [[nodiscard]] bool checkExists(Id upper_scan, Id lower_scan);
  [[nodiscard]] std::optional<CheckRow> check(Id id);
  [[nodiscard]] std::vector<CheckRow> checksOfTower(Id tower_id);
  [[nodiscard]] std::vector<CheckRow> checksPage(const CheckFilter& filter, Id after,
                                                 std::int64_t limit);
  /// Checks involving `scan_id` that have no report yet.
  [[nodiscard]] std::vector<CheckRow> unfinishedChecks(Id scan_id);
  void finishCheck(Id id, const std::string& report_json);
  void failCheck(Id id, const std::string& error);

  // Webhooks (StoreWebhooks.cpp). completeJob, failJob and createCheck write their event
  // into the outbox in their own transaction when the scan or tower has a callback URL.
  /// Sets the tower's callback URL (none: no callbacks), creating the tower if need be.
  void setTowerCallback(const std::string& tower, const std::optional<std::string>& url);
  [[nodiscard]] std::optional<std::string> towerCallback(const std::string& tower);
  /// Stores the tower's erection verdict ("pass" or "fail"); when it differs from the stored
  /// one and the tower has a callback URL, queues a tower.verdict_changed event with
  /// `data(previous)`, in the same transaction. Returns whether the verdict changed.
  bool setTowerVerdict(const std::string& tower, const std::string& verdict,
                       const VerdictData& data);
  /// Claims the oldest due delivery (pending and due by `now`, or delivering with a lapsed
  /// claim) whose URL has no older undelivered event, so each URL gets its events in order;
  /// counts the attempt and holds it until `lease_until`. Skips rows another node locks
  /// (FOR UPDATE SKIP LOCKED), so two nodes never claim one delivery. Times: UTC text, as
  /// the database writes them.
  [[nodiscard]] std::optional<WebhookDeliveryRow> claimWebhookDelivery(
      const std::string& now, const std::string& lease_until);
  /// Records the claimed attempt's outcome; false when the claim was lost meanwhile (it
  /// lapsed and another node took the delivery).
  bool finishWebhookDelivery(const WebhookDeliveryRow& claimed, const WebhookOutcome& outcome);
  [[nodiscard]] std::vector<WebhookDeliveryRow> webhookDeliveriesPage(
      std::optional<DeliveryState> state, Id after, std::int64_t limit);

  /// True when a trivial query answers (readiness).
  [[nodiscard]] bool ping();

 private:
  struct Lease {
    explicit Lease(Store& s);
    ~Lease();
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Store& store;
    std::unique_ptr<Connection> db;
  };

  Connector connect_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

/// The store `database_url` names (postgresql://…), or without one the SQLite file at
/// `sqlite_path`. Throws DbError for a URL of another scheme or a server that cannot be
/// reached.
[[nodiscard]] std::unique_ptr<Store> openStore(const std::string& database_url,
                                               const std::filesystem::path& sqlite_path);

}  // namespace towerscan::storage
