#pragma once
/// SQL shared by Store.cpp and StoreListings.cpp.

#include <string_view>

namespace towerscan::storage {

/// 1 when each scan of assembly check `c` is still the newest of its segment (the check
/// is current), else 0.
inline constexpr std::string_view kCheckCurrentSql =
    "((SELECT MAX(x.id) FROM scans x JOIN scans u ON u.segment_id = x.segment_id "
    " WHERE u.id = c.upper_scan) = c.upper_scan AND "
    "(SELECT MAX(x.id) FROM scans x JOIN scans l ON l.segment_id = x.segment_id "
    " WHERE l.id = c.lower_scan) = c.lower_scan)";

}  // namespace towerscan::storage
