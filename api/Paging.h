#pragma once
/// Cursor pagination of the listings (scans, jobs, assembly checks): `limit` (1–500, 50 by
/// default) and `cursor`, the opaque token of `links.next`, which carries the filters on.

#include "storage/Store.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::api {

struct PageRequest {
  /// Rows with ids above this one (0: from the start).
  storage::Id after = 0;
  std::int64_t limit = 50;
};

/// `limit` and `cursor` of the request; 400 when either is malformed.
[[nodiscard]] PageRequest pageRequest(const httplib::Request& req);

/// The list document's `limit` and `links`: `self`, and `next` (null without `next_after`),
/// the request's own query with the cursor after `next_after`.
[[nodiscard]] nlohmann::json pageLinks(const httplib::Request& req, const std::string& path,
                                       const PageRequest& page,
                                       std::optional<storage::Id> next_after);

/// Drops the row past `limit` that the caller read (it asks for limit + 1 rows) and returns
/// pageLinks of the page.
template <typename Row>
[[nodiscard]] nlohmann::json finishPage(const httplib::Request& req, const std::string& path,
                                        const PageRequest& page, std::vector<Row>& rows) {
  std::optional<storage::Id> next_after;
  if (static_cast<std::int64_t>(rows.size()) > page.limit) {
    rows.resize(static_cast<std::size_t>(page.limit));
    next_after = rows.back().id;
  }
  return pageLinks(req, path, page, next_after);
}

}  // namespace towerscan::api
