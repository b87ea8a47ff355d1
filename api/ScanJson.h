#pragma once
/// The scan and job documents the scan, job and tower routes answer with.

#include "storage/Store.h"

#include <nlohmann/json.hpp>

namespace towerscan::api {

/// A job with its state, timings and links (retry when it failed or was cancelled).
[[nodiscard]] nlohmann::json jobJson(const storage::JobRow& job);

/// A scan's fields, state, latest job and links.
[[nodiscard]] nlohmann::json scanSummary(storage::Store& store, const storage::ScanRow& scan);

}  // namespace towerscan::api
