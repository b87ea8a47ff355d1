#include "api/Metrics.h"

#include "api/Routes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

namespace towerscan::api {
namespace {

struct Sample {
  std::string name;
  std::map<std::string, std::string> labels;
  double value = 0.0;
};

struct Exposition {
  std::map<std::string, std::string> types;  ///< family → counter, gauge, histogram
  std::set<std::string> helped;
  std::vector<Sample> samples;
};

// Parses the text format strictly: every line is a HELP, a TYPE or `name{labels} value`.
Exposition parse(const std::string& text) {
  Exposition out;
  const std::regex help(R"(^# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) \S.*$)");
  const std::regex type(R"(^# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram)$)");
  const std::regex line(R"(^([a-zA-Z_:][a-zA-Z0-9_:]*)(\{(.*)\})? (\S+)$)");
  const std::regex label(R"re(([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\.)*)"(,|$))re");
  EXPECT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  std::istringstream lines(text);
  std::string l;
  while (std::getline(lines, l)) {
    std::smatch m;
    if (std::regex_match(l, m, help)) {
      EXPECT_TRUE(out.helped.insert(m[1]).second) << "HELP twice: " << l;
    } else if (std::regex_match(l, m, type)) {
      EXPECT_TRUE(out.types.emplace(m[1], m[2]).second) << "TYPE twice: " << l;
    } else if (std::regex_match(l, m, line)) {
      Sample s;
      s.name = m[1];
      std::string labels = m[3];
      for (std::sregex_iterator it(labels.begin(), labels.end(), label), end; it != end; ++it) {
        s.labels[(*it)[1]] = (*it)[2];
      }
      std::size_t consumed = 0;
      s.value = std::stod(m[4].str(), &consumed);
      EXPECT_EQ(consumed, m[4].length()) << l;
      out.samples.push_back(s);
    } else {
      ADD_FAILURE() << "not a valid exposition line: \"" << l << "\"";
    }
  }
  return out;
}

std::string family(const std::string& sample_name, const Exposition& e) {
  for (const std::string suffix : {"_bucket", "_sum", "_count"}) {
    if (sample_name.size() > suffix.size() &&
        sample_name.compare(sample_name.size() - suffix.size(), suffix.size(), suffix) == 0) {
      const std::string base = sample_name.substr(0, sample_name.size() - suffix.size());
      if (e.types.count(base) && e.types.at(base) == "histogram") return base;
    }
  }
  return sample_name;
}

// Histogram series of `name`, keyed by their labels without le.
struct Series {
  std::vector<std::pair<std::string, double>> buckets;  ///< le → cumulative count, in order
  double sum = -1.0;
  double count = -1.0;
};
std::map<std::string, Series> histograms(const Exposition& e, const std::string& name) {
  std::map<std::string, Series> out;
  for (const Sample& s : e.samples) {
    if (family(s.name, e) != name) continue;
    auto labels = s.labels;
    const std::string le = labels.count("le") ? labels.at("le") : "";
    labels.erase("le");
    std::string key;
    for (const auto& [k, v] : labels) key += k + "=" + v + ";";
    if (s.name == name + "_bucket") out[key].buckets.emplace_back(le, s.value);
    if (s.name == name + "_sum") out[key].sum = s.value;
    if (s.name == name + "_count") out[key].count = s.value;
  }
  return out;
}

void expectWellFormedHistograms(const Exposition& e) {
  for (const auto& [name, type] : e.types) {
    if (type != "histogram") continue;
    for (const auto& [key, series] : histograms(e, name)) {
      SCOPED_TRACE(name + " " + key);
      ASSERT_FALSE(series.buckets.empty());
      double previous_le = -1.0;
      double previous = 0.0;
      for (const auto& [le, count] : series.buckets) {
        const double bound = le == "+Inf" ? HUGE_VAL : std::stod(le);
        EXPECT_GT(bound, previous_le) << "bucket bounds must increase";
        EXPECT_GE(count, previous) << "buckets must be cumulative";
        previous_le = bound;
        previous = count;
      }
      EXPECT_EQ(series.buckets.back().first, "+Inf");
      EXPECT_EQ(series.buckets.back().second, series.count);
      EXPECT_GE(series.sum, 0.0);
    }
  }
}

double value(const Exposition& e, const std::string& name,
             const std::map<std::string, std::string>& labels = {}) {
  for (const Sample& s : e.samples) {
    if (s.name == name && s.labels == labels) return s.value;
  }
  return -1.0;
}

TEST(MetricsTest, TextFormatParsesBackWithEverySampleUnderADeclaredFamily) {
  Metrics metrics;
  metrics.countRequest("GET", "/api/v1/jobs/12", 200, 0.004);
  metrics.countRequest("GET", "/api/v1/jobs/13", 200, 0.02);
  metrics.countRequest("GET", "/api/v1/jobs/12/x", 404, 0.001);
  metrics.countRequest("BREW", "/coffee", 405, 0.001);
  metrics.countRequest("PUT", "/api/v1/scans", 202, 42.0);
  metrics.countUploadBytes(1234);
  metrics.countUploadBytes(0);
  metrics.observeStage("read", 0.3);
  metrics.observeStage("read", 700.0);
  metrics.observeStage("contours.upper", 0.012);
  ScrapeValues values;
  values.jobs = {2, 1, 5, 1, 0};
  values.active_uploads = 1;
  const Exposition e = parse(metrics.render(values));

  for (const Sample& s : e.samples) {
    const std::string f = family(s.name, e);
    EXPECT_TRUE(e.types.count(f)) << s.name << " has no TYPE";
    EXPECT_TRUE(e.helped.count(f)) << s.name << " has no HELP";
  }
  EXPECT_EQ(e.types.at("towerscan_http_requests_total"), "counter");
  EXPECT_EQ(e.types.at("towerscan_stage_duration_seconds"), "histogram");
  EXPECT_EQ(e.types.at("towerscan_jobs"), "gauge");
  expectWellFormedHistograms(e);

  EXPECT_EQ(value(e, "towerscan_http_requests_total",
                  {{"method", "GET"}, {"route", "/api/v1/jobs/{id}"}, {"status", "200"}}),
            2.0);
  EXPECT_EQ(value(e, "towerscan_http_requests_total",
                  {{"method", "GET"}, {"route", "other"}, {"status", "404"}}),
            1.0);
  EXPECT_EQ(value(e, "towerscan_http_requests_total",
                  {{"method", "other"}, {"route", "other"}, {"status", "405"}}),
            1.0);
  EXPECT_EQ(value(e, "towerscan_upload_bytes_total"), 1234.0);
  EXPECT_EQ(value(e, "towerscan_uploads_active"), 1.0);
  EXPECT_EQ(value(e, "towerscan_jobs", {{"state", "succeeded"}}), 5.0);
  EXPECT_EQ(value(e, "towerscan_jobs", {{"state", "cancelled"}}), 0.0);
  EXPECT_EQ(value(e, "towerscan_queue_length"), 2.0);
  EXPECT_GT(value(e, "process_start_time_seconds"), 1.6e9);
  EXPECT_GT(value(e, "process_resident_memory_bytes"), 0.0);

  const auto stages = histograms(e, "towerscan_stage_duration_seconds");
  ASSERT_EQ(stages.size(), 2U);
  const Series& read = stages.at("stage=read;");
  EXPECT_EQ(read.count, 2.0);
  EXPECT_DOUBLE_EQ(read.sum, 700.3);
  EXPECT_EQ(read.buckets.front(), (std::pair<std::string, double>{"0.01", 0.0}));
  // 700 s is beyond the last finite bound (10 min): only +Inf holds it.
  EXPECT_EQ(read.buckets[read.buckets.size() - 2].second, 1.0);
  EXPECT_EQ(stages.at("stage=contours.upper;").buckets[1].second, 1.0);  // le 0.025

  const auto durations = histograms(e, "towerscan_http_request_duration_seconds");
  const Series& jobs = durations.at("method=GET;route=/api/v1/jobs/{id};");
  EXPECT_EQ(jobs.count, 2.0);
  EXPECT_NEAR(jobs.sum, 0.024, 1e-12);
}

TEST(MetricsTest, AnEmptyRegistryStillDeclaresEveryFamily) {
  const Exposition e = parse(Metrics().render({}));
  for (const std::string name :
       {"towerscan_http_requests_total", "towerscan_http_request_duration_seconds",
        "towerscan_upload_bytes_total", "towerscan_jobs", "towerscan_queue_length",
        "towerscan_stage_duration_seconds", "process_start_time_seconds"}) {
    EXPECT_TRUE(e.types.count(name)) << name;
  }
  EXPECT_EQ(value(e, "towerscan_upload_bytes_total"), 0.0);
}

TEST(MetricsTest, RouteMatchingAgreesWithTheRoutePatterns) {
  const std::vector<std::string> paths = {"/healthz",
                                          "/metrics",
                                          "/metrics/",
                                          "/api/v1/scans",
                                          "/api/v1/scans/",
                                          "/api/v1/scans/7",
                                          "/api/v1/scans/007/analysis",
                                          "/api/v1/scans/7x",
                                          "/api/v1/scans/7/faces/upper/contour",
                                          "/api/v1/scans/7/faces/lower/contour",
                                          "/api/v1/scans/7/faces/side/contour",
                                          "/api/v1/scans/7/faces/upperlower/contour",
                                          "/api/v1/jobs/12/retry",
                                          "/api/v1/jobs/12/",
                                          "/api/v1/towers",
                                          "/api/v1/towers//segments",
                                          "/api/v1/towers/T1/segments",
                                          "/api/v1/towers/../../etc/segments",
                                          "/api/v1/towers/a/segments/segments",
                                          "/api/v1/towers/T1/assembly-checks",
                                          "/api/v1/assembly-checks/3",
                                          "",
                                          "/",
                                          "/api/v1/assembly-checks/3/plot.svg"};
  for (const std::string method : {"GET", "POST", "PUT", "DELETE", "HEAD"}) {
    for (const std::string& path : paths) {
      std::optional<std::size_t> expected;
      for (std::size_t i = 0; i < routes().size(); ++i) {
        const Route& r = routes()[i];
        if (methodName(r.method) == method &&
            std::regex_match(path, std::regex(routePattern(r.path)))) {
          expected = i;
          break;
        }
      }
      EXPECT_EQ(matchRoute(method, path), expected) << method << " " << path;
    }
  }
  EXPECT_TRUE(matchRoute("GET", "/api/v1/towers/a/b/segments").has_value());
  EXPECT_FALSE(matchRoute("GET", "/api/v1/towers//segments").has_value());
}

TEST(MetricsTest, CountsFromManyThreadsAddUp) {
  Metrics metrics;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&metrics] {
      for (int i = 0; i < 5000; ++i) {
        metrics.countRequest("GET", "/healthz", 200, 0.0001);
        metrics.countUploadBytes(3);
        if (i % 100 == 0) metrics.observeStage("faces", 1.0);
      }
    });
  }
  for (auto& t : threads) t.join();
  const Exposition e = parse(metrics.render({}));
  EXPECT_EQ(value(e, "towerscan_http_requests_total",
                  {{"method", "GET"}, {"route", "/healthz"}, {"status", "200"}}),
            20000.0);
  EXPECT_EQ(value(e, "towerscan_upload_bytes_total"), 60000.0);
  EXPECT_EQ(value(e, "towerscan_stage_duration_seconds_count", {{"stage", "faces"}}), 200.0);
}

}  // namespace
}  // namespace towerscan::api
