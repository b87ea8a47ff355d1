#include "service/AnalysisJob.h"

#include "engine/core/Error.h"
#include "engine/io/FormatName.h"
#include "engine/io/ScanReader.h"
#include "engine/io/UnitsCheck.h"
#include "service/StoredAnalysis.h"
#include "storage/ScanFiles.h"

#include <chrono>
#include <new>
#include <optional>
#include <span>
#include <stdexcept>

namespace towerscan::service {
namespace {

using Clock = std::chrono::steady_clock;

// A face's picture sample as x, y floats; empty without the face.
std::span<const float> sampleXy(const std::optional<engine::FaceAnalysis>& face) {
  static_assert(sizeof(Eigen::Vector2f) == 2 * sizeof(float));
  if (!face || face->sample_mm.empty()) return {};
  return {face->sample_mm.front().data(), 2 * face->sample_mm.size()};
}

struct Stop {
  enum class Why { Shutdown, Cancelled, LeaseLost } why;
};

}  // namespace

std::vector<engine::StationFile> stationFiles(
    const std::vector<storage::StationFileRow>& rows,
    const std::vector<std::unique_ptr<storage::ReadableFile>>& opened) {
  std::vector<engine::StationFile> files;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const storage::StationFileRow& row = rows[i];
    engine::StationFile file;
    file.path = opened.at(i)->path();
    file.label = row.original_name.value_or("station " + std::to_string(row.index));
    file.format = engine::formatFromName(row.format);
    if (row.transform) {
      file.transform =
          Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(row.transform->data());
    }
    files.push_back(std::move(file));
  }
  return files;
}

void runJob(storage::Store& store, const storage::JobRow& job, const JobOptions& options,
            const std::function<bool()>& keep_going) {
  // Every write is the lease's: a worker that lost it (another node took the job over)
  // changes nothing.
  const std::string holder = job.lease_owner.value_or("");
  const auto scan = store.scan(job.scan_id);
  if (!scan) {
    store.failJob(job.id, "scan " + std::to_string(job.scan_id) + " no longer exists", holder);
    return;
  }
  const std::string label = "scan " + std::to_string(scan->id);
  auto last_write = Clock::now() - std::chrono::hours(1);
  std::string last_stage;
  std::optional<Stop> stop;
  const auto boundary = [&](std::string_view stage, double progress) {
    if (!keep_going()) {
      stop = Stop{Stop::Why::Shutdown};
      return false;
    }
    if (store.cancelRequested(job.id)) {
      stop = Stop{Stop::Why::Cancelled};
      return false;
    }
    const auto now = Clock::now();
    if (stage != last_stage ||
        now - last_write >= std::chrono::milliseconds(options.progress_interval_ms)) {
      if (!store.updateProgress(job.id, std::string(stage), progress, holder) && !holder.empty()) {
        stop = Stop{Stop::Why::LeaseLost};
        return false;
      }
      last_stage = stage;
      last_write = now;
    }
    return true;
  };

  std::vector<storage::StationFileRow> station_rows;
  // The files, open until the job ends: the failure reasons name them too.
  std::unique_ptr<storage::ReadableFile> scan_file;
  std::vector<std::unique_ptr<storage::ReadableFile>> station_files;
  try {
    if (!options.files) throw std::logic_error("the job has no file store");
    scan_file = options.files->open(scan->file_path);
    station_rows = store.stationFiles(scan->id);
    for (const auto& row : station_rows) station_files.push_back(options.files->open(row.path));
    if (!boundary("read", 0.0))
      throw engine::Error("read", "stopped", engine::ErrorKind::Cancelled);
    engine::ReadParams read;
    read.units = engine::parseUnits(scan->units).value_or(engine::Units::Millimetres);
    read.format = engine::formatFromName(scan->format);
    read.progress = [&](std::string_view stage, double share) {
      return boundary(stage, 0.05 * share);
    };
    std::optional<engine::StationsScan> stations;
    engine::ScanData data;
    if (station_rows.empty()) {
      data = engine::readScan(scan_file->path(), read);
    } else {
      engine::StationsParams params;
      params.units = read.units;
      params.register_icp = scan->register_method == "icp";
      params.icp.threads = options.execution.threads;
      stations = engine::readStations(stationFiles(station_rows, station_files), params);
      data = std::move(stations->data);
    }
    if (options.stage_finished) options.stage_finished("read", data.elapsed_ms);
    // Before the analysis, whose failure on a scan 1000 times too small would say nothing.
    const auto doubt = engine::doubtUnits(engine::boundsOf(data.cloud).extent_mm(), data.units);
    if (doubt) {
      throw engine::Error("units", doubt->likely
                                       ? doubt->message + "; if so, upload it again with units=" +
                                             engine::unitsName(*doubt->likely)
                                       : doubt->message);
    }
    if (!boundary("analyse", 0.05)) {
      throw engine::Error("read", "stopped", engine::ErrorKind::Cancelled);
    }
    const engine::ScanAnalysis analysis =
        engine::analyzeScan(std::move(data.cloud), options.analysis, options.execution, boundary);
    const std::string record = storedAnalysisText(analysis, options.analysis, options.execution,
                                                  data, stations ? &*stations : nullptr);
    // Before the job shows succeeded, so that its stage timings are counted by then.
    if (options.stage_finished) {
      for (const auto& t : analysis.timings) options.stage_finished(t.stage, t.elapsed_ms);
    }
    // Before the analysis, so that an analysed scan always has its pictures' points.
    store.putFaceSamples(scan->id, sampleXy(analysis.upper), sampleXy(analysis.lower));
    if (!store.completeJob(job.id, scan->id, record, analysis.upper.has_value(),
                           analysis.lower.has_value(), holder)) {
      stop = Stop{Stop::Why::LeaseLost};
      throw engine::Error("store", "lease lost", engine::ErrorKind::Cancelled);
    }
    if (options.log) options.log("job " + std::to_string(job.id) + " succeeded (" + label + ")");
  } catch (const engine::Error& e) {
    if (e.kind() == engine::ErrorKind::Cancelled) {
      const std::string name = "job " + std::to_string(job.id);
      if (stop && stop->why == Stop::Why::LeaseLost) {
        if (options.log) options.log(name + " left to the worker that took over its lease");
      } else if (stop && stop->why == Stop::Why::Shutdown) {
        store.requeueJob(job.id, holder);
        if (options.log) options.log(name + " re-queued at shutdown");
      } else {
        store.markCancelled(job.id, holder);
        if (options.log) options.log(name + " cancelled");
      }
      return;
    }
    std::string reason = e.what();
    if (scan_file) reason = storage::scrubPath(reason, scan_file->path().string(), label);
    for (std::size_t i = 0; i < station_files.size(); ++i) {
      reason = storage::scrubPath(reason, station_files[i]->path().string(),
                                  label + " station " + std::to_string(station_rows[i].index));
    }
    store.failJob(job.id, reason, holder);
    if (options.log) options.log("job " + std::to_string(job.id) + " failed: " + reason);
  } catch (const std::bad_alloc&) {
    store.failJob(job.id, "out of memory while analysing " + label, holder);
  } catch (const std::exception& e) {
    store.failJob(job.id, "internal error while analysing " + label + "; see the server log",
                  holder);
    if (options.log) options.log("job " + std::to_string(job.id) + " internal error: " + e.what());
  }
}
}  // namespace towerscan::service
