#include "engine/io/FormatName.h"

namespace towerscan::engine {

std::optional<ScanFormat> formatFromName(std::string_view name) {
  for (const ScanFormat format :
       {ScanFormat::Ply, ScanFormat::Pcd, ScanFormat::Xyz, ScanFormat::Pts, ScanFormat::Csv,
        ScanFormat::Ptx, ScanFormat::Las, ScanFormat::Laz, ScanFormat::E57}) {
    if (formatName(format) == name) return format;
  }
  return std::nullopt;
}

}  // namespace towerscan::engine
