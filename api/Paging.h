#pragma once
/// Cursor pagination of the listings (scans, jobs, assembly checks, towers and a tower's
/// segments and checks): `limit` (1–500, 50 by default) and `cursor`, the opaque token of
/// `links.next`, which carries the filters on.

#include "storage/Store.h"

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

namespace towerscan::api {

struct PageRequest {
  /// Rows with ids above this one, or after it in a list kept in another order (0: from the
  /// start).
  storage::Id after = 0;
  std::int64_t limit = 50;
};

/// `limit` and `cursor` of the request; 400 when either is malformed.
[[nodiscard]] PageRequest pageRequest(const httplib::Request& req);

/// Throws the 400 of a cursor this server did not give.
[[noreturn]] void failBadCursor();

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

/// One page of `rows`, a whole list in its own order (towers by name, segments by order):
/// the rows after the one whose id is the cursor's, and pageLinks of the page. Such rows are
/// never deleted, so the cursor's row is always there; a row added before it is not shown.
template <typename Row>
[[nodiscard]] nlohmann::json pageOfList(const httplib::Request& req, const std::string& path,
                                        const PageRequest& page, std::vector<Row>& rows) {
  auto first = rows.begin();
  if (page.after != 0) {
    first =
        std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.id == page.after; });
    if (first == rows.end()) failBadCursor();
    ++first;
  }
  const auto kept = std::min<std::ptrdiff_t>(std::distance(first, rows.end()), page.limit + 1);
  rows = std::vector<Row>(std::make_move_iterator(first), std::make_move_iterator(first + kept));
  return finishPage(req, path, page, rows);
}

}  // namespace towerscan::api
