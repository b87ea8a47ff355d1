// Prometheus text exposition format 0.0.4:
// https://prometheus.io/docs/instrumenting/exposition_formats/
#include "api/Metrics.h"

#include "api/Routes.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <fstream>

namespace towerscan::api {
namespace {

// Uploads of a few GB take minutes; polls take milliseconds.
constexpr std::array kRequestBounds = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,  0.25,
                                       0.5,   1.0,    2.5,   5.0,  10.0,  30.0, 60.0, 300.0};
// From a 10 ms corner fit to a 10 min denoise of a 30M-point scan.
constexpr std::array kStageBounds = {0.01, 0.025, 0.05, 0.1,  0.25,  0.5,   1.0,  2.5,
                                     5.0,  10.0,  25.0, 60.0, 120.0, 300.0, 600.0};

// Methods of requests that match no route; anything else counts as "other".
constexpr std::array<std::string_view, 7> kMethods = {"GET",   "HEAD",    "POST",  "PUT",
                                                      "PATCH", "OPTIONS", "DELETE"};

// Statuses 100–599 have a slot each; slot 0 takes anything else.
constexpr std::size_t kStatusSlots = 501;

// routePattern()'s semantics: {id} one path segment, {face} upper|lower, {tower} one or
// more of anything; the whole path must match.
bool matchTemplate(std::string_view tpl, std::string_view path) {
  while (!tpl.empty() && tpl.front() != '{') {
    if (path.empty() || path.front() != tpl.front()) return false;
    tpl.remove_prefix(1);
    path.remove_prefix(1);
  }
  if (tpl.empty()) return path.empty();
  const std::size_t close = tpl.find('}');
  const std::string_view name = tpl.substr(1, close - 1);
  const std::string_view rest = tpl.substr(close + 1);
  if (name == "face") {
    for (const std::string_view side : {std::string_view("upper"), std::string_view("lower")}) {
      if (path.starts_with(side) && matchTemplate(rest, path.substr(side.size()))) return true;
    }
    return false;
  }
  std::size_t longest = path.size();
  if (name != "tower") longest = std::min(path.find('/'), path.size());
  for (std::size_t n = longest; n >= 1; --n) {
    if (matchTemplate(rest, path.substr(n))) return true;
  }
  return false;
}

std::string number(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string escapeLabel(std::string_view value) {
  std::string out;
  for (const char c : value) {
    if (c == '\\' || c == '"') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

void family(std::string& out, std::string_view name, std::string_view type, std::string_view help) {
  out.append("# HELP ").append(name).append(" ").append(help).append("\n");
  out.append("# TYPE ").append(name).append(" ").append(type).append("\n");
}

void sample(std::string& out, std::string_view name, std::string_view labels, double value) {
  out.append(name);
  if (!labels.empty()) out.append("{").append(labels).append("}");
  out.append(" ").append(number(value)).append("\n");
}

double unixNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Resident set size from /proc/self/statm (pages); 0 where there is no /proc.
double residentBytes() {
  std::ifstream statm("/proc/self/statm");
  unsigned long long size = 0;
  unsigned long long resident = 0;
  if (!(statm >> size >> resident)) return 0.0;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE));
}

}  // namespace

std::optional<std::size_t> matchRoute(std::string_view method, std::string_view path) {
  const auto table = routes();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (methodName(table[i].method) == method && matchTemplate(table[i].path, path)) return i;
  }
  return std::nullopt;
}

Histogram::Histogram(std::span<const double> upper_bounds)
    : bounds_(upper_bounds),
      counts_(std::make_unique<std::atomic<std::uint64_t>[]>(upper_bounds.size() + 1)) {}

void Histogram::observe(double value) {
  std::size_t bucket = 0;
  while (bucket < bounds_.size() && value > bounds_[bucket]) ++bucket;
  counts_[bucket].fetch_add(1, std::memory_order_relaxed);
  sum_.fetch_add(value, std::memory_order_relaxed);
}

std::uint64_t Histogram::count() const {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i <= bounds_.size(); ++i) n += counts_[i].load(std::memory_order_relaxed);
  return n;
}

void Histogram::render(std::string& out, std::string_view name, std::string_view labels) const {
  const std::string prefix = labels.empty() ? std::string() : std::string(labels) + ",";
  std::uint64_t cumulative = 0;
  for (std::size_t i = 0; i <= bounds_.size(); ++i) {
    cumulative += counts_[i].load(std::memory_order_relaxed);
    const std::string le = i < bounds_.size() ? number(bounds_[i]) : "+Inf";
    sample(out, std::string(name) + "_bucket", prefix + "le=\"" + le + "\"",
           static_cast<double>(cumulative));
  }
  // _count is the +Inf bucket's figure, so a scrape between two updates stays consistent.
  sample(out, std::string(name) + "_sum", labels, sum_.load(std::memory_order_relaxed));
  sample(out, std::string(name) + "_count", labels, static_cast<double>(cumulative));
}

Metrics::Metrics()
    : start_time_s_(unixNow()),
      slots_(routes().size() + kMethods.size() + 1),
      requests_(std::make_unique<std::atomic<std::uint64_t>[]>(slots_ * kStatusSlots)) {
  durations_.reserve(slots_);
  for (std::size_t i = 0; i < slots_; ++i) {
    durations_.push_back(std::make_unique<Histogram>(kRequestBounds));
  }
}

std::size_t Metrics::slotOf(std::string_view method, std::string_view path) const {
  if (const auto route = matchRoute(method, path)) return *route;
  std::size_t m = 0;
  while (m < kMethods.size() && kMethods[m] != method) ++m;
  return routes().size() + m;
}

std::string Metrics::slotLabels(std::size_t slot) const {
  const auto table = routes();
  if (slot < table.size()) {
    return "method=\"" + std::string(methodName(table[slot].method)) + "\",route=\"" +
           escapeLabel(table[slot].path) + "\"";
  }
  const std::size_t m = slot - table.size();
  const std::string_view method = m < kMethods.size() ? kMethods[m] : "other";
  return "method=\"" + std::string(method) + "\",route=\"other\"";
}

void Metrics::countRequest(std::string_view method, std::string_view path, int status,
                           double seconds) {
  const std::size_t slot = slotOf(method, path);
  const std::size_t code =
      status >= 100 && status <= 599 ? static_cast<std::size_t>(status - 99) : 0;
  requests_[slot * kStatusSlots + code].fetch_add(1, std::memory_order_relaxed);
  durations_[slot]->observe(seconds);
}

void Metrics::countUploadBytes(std::uint64_t bytes) {
  upload_bytes_.fetch_add(bytes, std::memory_order_relaxed);
}

void Metrics::observeStage(std::string_view stage, double seconds) {
  const std::lock_guard lock(stages_mutex_);
  auto it = stages_.find(stage);
  if (it == stages_.end()) it = stages_.try_emplace(std::string(stage), kStageBounds).first;
  it->second.observe(seconds);
}

std::string Metrics::render(const ScrapeValues& values) const {
  std::string out;
  family(out, "towerscan_http_requests_total", "counter",
         "HTTP requests answered, by method, route template (\"other\" for no route) and status.");
  for (std::size_t slot = 0; slot < slots_; ++slot) {
    for (std::size_t code = 0; code < kStatusSlots; ++code) {
      const std::uint64_t n = requests_[slot * kStatusSlots + code].load(std::memory_order_relaxed);
      if (n == 0) continue;
      const std::string status = code == 0 ? "other" : std::to_string(code + 99);
      sample(out, "towerscan_http_requests_total", slotLabels(slot) + ",status=\"" + status + "\"",
             static_cast<double>(n));
    }
  }
  family(out, "towerscan_http_request_duration_seconds", "histogram",
         "Time from the start of a request to its answer, by method and route template.");
  for (std::size_t slot = 0; slot < slots_; ++slot) {
    if (durations_[slot]->count() > 0) {
      durations_[slot]->render(out, "towerscan_http_request_duration_seconds", slotLabels(slot));
    }
  }
  family(out, "towerscan_upload_bytes_total", "counter",
         "Bytes of scan upload bodies received, refused uploads included.");
  sample(out, "towerscan_upload_bytes_total", "",
         static_cast<double>(upload_bytes_.load(std::memory_order_relaxed)));
  family(out, "towerscan_uploads_active", "gauge", "Uploads being received now.");
  sample(out, "towerscan_uploads_active", "", values.active_uploads);

  static constexpr std::array<std::string_view, 5> kStates = {"queued", "running", "succeeded",
                                                              "failed", "cancelled"};
  family(out, "towerscan_jobs", "gauge", "Analysis jobs in the database, by state.");
  for (std::size_t i = 0; i < kStates.size(); ++i) {
    sample(out, "towerscan_jobs", "state=\"" + std::string(kStates[i]) + "\"",
           static_cast<double>(values.jobs[i]));
  }
  family(out, "towerscan_queue_length", "gauge", "Jobs queued and not yet taken by a worker.");
  sample(out, "towerscan_queue_length", "", static_cast<double>(values.jobs[0]));

  family(out, "towerscan_stage_duration_seconds", "histogram",
         "Duration of each finished pipeline stage of a job (read, preprocess, faces, "
         "contours.<face>, corners.<face>).");
  {
    const std::lock_guard lock(stages_mutex_);
    for (const auto& [stage, histogram] : stages_) {
      histogram.render(out, "towerscan_stage_duration_seconds",
                       "stage=\"" + escapeLabel(stage) + "\"");
    }
  }

  family(out, "process_start_time_seconds", "gauge", "Start time of the process, Unix seconds.");
  sample(out, "process_start_time_seconds", "", start_time_s_);
  family(out, "process_resident_memory_bytes", "gauge", "Resident memory of the process, bytes.");
  sample(out, "process_resident_memory_bytes", "", residentBytes());
  return out;
}

}  // namespace towerscan::api
