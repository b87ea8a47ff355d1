#include "storage/FileStore.h"

#include <cerrno>
#include <charconv>
#include <set>

namespace towerscan::storage {

bool FileError::noSpace() const {
  return errno_ == ENOSPC || errno_ == EDQUOT;
}

std::string scanKey(std::int64_t scan_id, std::string_view extension) {
  return "scans/" + std::to_string(scan_id) + "." + std::string(extension);
}

std::optional<std::int64_t> scanIdOfKey(const std::string& key) {
  constexpr std::string_view kFolder = "scans/";
  if (key.compare(0, kFolder.size(), kFolder) != 0) return std::nullopt;
  const char* begin = key.data() + kFolder.size();
  const char* end = key.data() + key.size();
  std::int64_t id = 0;
  const auto [stop, ec] = std::from_chars(begin, end, id);
  if (ec != std::errc{} || stop == begin || stop == end || *stop != '.') return std::nullopt;
  return id;
}

int removeOrphanScans(const FileStore& store, const std::vector<std::int64_t>& known_scan_ids) {
  const std::set<std::int64_t> known(known_scan_ids.begin(), known_scan_ids.end());
  int removed = 0;
  for (const std::string& key : store.keys()) {
    const auto id = scanIdOfKey(key);
    if (!id || known.count(*id)) continue;
    try {
      if (store.remove(key)) ++removed;
    } catch (const FileError&) {
      // Left for the next start: a sweep that cannot remove a file harms nothing.
    }
  }
  return removed;
}

}  // namespace towerscan::storage
