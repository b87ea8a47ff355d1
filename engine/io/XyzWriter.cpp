#include "engine/io/XyzWriter.h"

#include "engine/io/OutputFile.h"

#include <string>

namespace towerscan::engine {

void writeXyz(const std::filesystem::path& path, const Cloud& cloud, const XyzWriteParams& params) {
  const double per_mm = 1.0 / unitScaleMm(params.units);
  const std::string separator(1, params.separator);
  io_detail::OutputFile out(path, "io.xyz");
  if (params.header) out.write("x" + separator + "y" + separator + "z\n");
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d p = cloud.world(i) * per_mm;
    out.writeFixed(p.x(), params.decimals);
    out.write(separator);
    out.writeFixed(p.y(), params.decimals);
    out.write(separator);
    out.writeFixed(p.z(), params.decimals);
    out.write("\n");
  }
  out.close();
}

}  // namespace towerscan::engine
