#include "engine/io/PtxWriter.h"

#include "engine/core/Error.h"
#include "engine/io/OutputFile.h"

#include <string>

namespace towerscan::engine {

void writePtx(const std::filesystem::path& path, const std::vector<PtxStation>& stations,
              Units units) {
  if (stations.empty()) throw Error("io.ptx", path.string() + ": no stations to write");
  const double per_mm = 1.0 / unitScaleMm(units);
  // Micrometre resolution in either unit.
  const int decimals = units == Units::Metres ? 6 : 3;
  io_detail::OutputFile out(path, "io.ptx");

  for (std::size_t s = 0; s < stations.size(); ++s) {
    const PtxStation& station = stations[s];
    std::size_t columns = static_cast<std::size_t>(std::max(station.columns, 0));
    std::size_t rows = static_cast<std::size_t>(std::max(station.rows, 0));
    if (columns == 0 && rows == 0) {
      columns = 1;
      rows = station.cloud.size();
    }
    if (columns * rows < station.cloud.size()) {
      throw Error("io.ptx", path.string() + ": station " + std::to_string(s) + " has " +
                                std::to_string(station.cloud.size()) + " points but a " +
                                std::to_string(columns) + " x " + std::to_string(rows) + " grid");
    }
    out.write(std::to_string(columns) + "\n" + std::to_string(rows) + "\n");

    const Eigen::Matrix3d rotation = station.station_to_common.linear();
    const Eigen::Vector3d translation = station.station_to_common.translation() * per_mm;
    auto writeRow = [&out](const Eigen::Vector3d& v, const char* tail) {
      out.writeNumber(v.x());
      out.write(" ");
      out.writeNumber(v.y());
      out.write(" ");
      out.writeNumber(v.z());
      out.write(tail);
    };
    writeRow(translation, "\n");
    for (int axis = 0; axis < 3; ++axis) writeRow(rotation.col(axis), "\n");
    // Row-vector convention: row i is the image of axis i, the last row the translation.
    for (int axis = 0; axis < 3; ++axis) writeRow(rotation.col(axis), " 0\n");
    writeRow(translation, " 1\n");

    for (std::size_t i = 0; i < station.cloud.size(); ++i) {
      const Eigen::Vector3d p = station.cloud.world(i) * per_mm;
      for (int axis = 0; axis < 3; ++axis) {
        out.writeFixed(p[axis], decimals);
        out.write(" ");
      }
      out.write("0.5\n");
    }
    for (std::size_t i = station.cloud.size(); i < columns * rows; ++i) out.write("0 0 0 0\n");
  }
  out.close();
}

}  // namespace towerscan::engine
