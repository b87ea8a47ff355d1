// Leica PTX reader. Per station: columns, rows, scanner position, three scanner axes, then
// a 4x4 transform in row-vector convention (p_common = [x y z 1] * M, translation in the
// last row), then columns * rows points "x y z [intensity [r g b]]"; "0 0 0" is no return.
#include "engine/io/PtxReader.h"

#include "engine/core/Stopwatch.h"
#include "engine/io/MappedFile.h"
#include "engine/io/ReadSupport.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace towerscan::engine {
namespace {

using io_detail::TextCursor;

constexpr ScanFormat kPtx = ScanFormat::Ptx;
constexpr std::size_t kReleaseEvery = std::size_t{1} << 16;  // points between page releases

class PtxParser {
 public:
  PtxParser(const std::filesystem::path& path, std::string_view text)
      : path_(path), cursor_(text.data(), text.data() + text.size()) {}

  TextCursor& cursor() { return cursor_; }

  [[nodiscard]] Error error(const std::string& why) const {
    return io_detail::readError(path_, kPtx,
                                "station " + std::to_string(station_ + 1) + ", line " +
                                    std::to_string(cursor_.lineNumber()) + ": " + why);
  }
  void setStation(std::size_t station) { station_ = station; }

  std::uint64_t integerLine(const char* what) {
    cursor_.skipBlankLines();
    if (cursor_.atEnd()) throw error(std::string("truncated header: no ") + what);
    const auto value = cursor_.integer();
    if (!value || !cursor_.atLineEnd()) {
      throw error(std::string("expected ") + what + ", found \"" +
                  io_detail::excerpt(cursor_.restOfLine()) + "\"");
    }
    cursor_.nextLine();
    return *value;
  }

  template <int N>
  Eigen::Matrix<double, N, 1> numbersLine(const char* what) {
    cursor_.skipBlankLines();
    if (cursor_.atEnd()) throw error(std::string("truncated header: no ") + what);
    Eigen::Matrix<double, N, 1> values;
    for (int i = 0; i < N; ++i) {
      const auto value = cursor_.number();
      if (!value || !std::isfinite(*value)) {
        throw error("expected " + std::to_string(N) + " numbers for " + what + ", found \"" +
                    io_detail::excerpt(cursor_.restOfLine()) + "\"");
      }
      values[i] = *value;
    }
    if (!cursor_.atLineEnd()) {
      throw error("more than " + std::to_string(N) + " numbers for " + what);
    }
    cursor_.nextLine();
    return values;
  }

 private:
  const std::filesystem::path& path_;
  TextCursor cursor_;
  std::size_t station_ = 0;
};

}  // namespace

ScanData readPtx(const std::filesystem::path& path, const ReadParams& params) {
  const Stopwatch stopwatch;
  io_detail::MappedFile file(path, "io.ptx");
  const std::string_view text = file.view();
  const Units units = params.units.value_or(defaultUnits(ScanFormat::Ptx));
  io_detail::CloudBuilder builder(units, &params.progress);
  const std::size_t lines = file.countLines();
  builder.reserve(lines);
  PtxParser parser(path, text);
  TextCursor& cursor = parser.cursor();

  std::vector<std::uint16_t> station_of_point;  // filled from the second station on
  std::vector<Eigen::Vector3d> origins;
  std::size_t stations = 0;
  std::size_t header_points = 0;
  std::size_t no_return = 0;
  std::size_t since_release = 0;
  while (true) {
    cursor.skipBlankLines();
    if (cursor.atEnd()) break;
    parser.setStation(stations);
    if (stations > std::numeric_limits<std::uint16_t>::max()) {
      throw parser.error("more stations than supported (65536)");
    }
    if (stations == 1) {
      station_of_point.reserve(lines);
      station_of_point.assign(builder.size(), 0);
    }
    const std::uint64_t columns = parser.integerLine("the number of columns");
    const std::uint64_t rows = parser.integerLine("the number of rows");
    parser.numbersLine<3>("the scanner position");
    for (int axis = 0; axis < 3; ++axis) parser.numbersLine<3>("a scanner axis");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) m.row(r) = parser.numbersLine<4>("the 4x4 transform").transpose();
    if ((m.col(3) - Eigen::Vector4d::UnitW()).cwiseAbs().maxCoeff() > 1e-9) {
      throw parser.error(
          "the 4x4 transform's last column is not 0 0 0 1; PTX keeps the translation in the "
          "last row");
    }
    const Eigen::Matrix3d rotation = m.topLeftCorner<3, 3>().transpose();
    const Eigen::Vector3d translation = m.row(3).head<3>().transpose();
    // The points are in the scanner's own frame, so the scanner stands at the translation.
    origins.push_back(translation * unitScaleMm(units));

    // Each point takes at least "0 0 0\n": refuse grids the rest of the file cannot hold.
    const std::size_t left = text.size() - cursor.offset();
    if (columns != 0 && rows > left / 6 / columns) {
      throw parser.error("the header declares " + std::to_string(columns) + " x " +
                         std::to_string(rows) + " points, more than the file could hold");
    }
    const std::size_t cells = columns * rows;
    header_points += cells;
    for (std::size_t i = 0; i < cells; ++i) {
      cursor.skipBlankLines();
      if (cursor.atEnd()) {
        throw parser.error("truncated data: " + std::to_string(i) + " of " + std::to_string(cells) +
                           " points");
      }
      const auto x = cursor.number();
      const auto y = x ? cursor.number() : std::nullopt;
      const auto z = y ? cursor.number() : std::nullopt;
      if (!z) {
        throw parser.error("expected a point \"x y z ...\", found \"" +
                           io_detail::excerpt(cursor.restOfLine()) + "\"");
      }
      cursor.nextLine();
      if (*x == 0.0 && *y == 0.0 && *z == 0.0) {
        ++no_return;
        continue;
      }
      const std::size_t before = builder.size();
      const Eigen::Vector3d p = rotation * Eigen::Vector3d(*x, *y, *z) + translation;
      builder.add(p.x(), p.y(), p.z());
      if (stations > 0 && builder.size() > before) {
        station_of_point.push_back(static_cast<std::uint16_t>(stations));
      }
      if (++since_release == kReleaseEvery) {
        file.releaseBefore(cursor.offset());
        since_release = 0;
      }
    }
    ++stations;
  }
  if (stations == 0) throw io_detail::readError(path, kPtx, "the file holds no station");
  if (no_return > 0 && no_return == header_points) {
    throw io_detail::readError(
        path, kPtx, "all " + std::to_string(header_points) + " points are \"0 0 0\" (no return)");
  }
  ScanData result = builder.finish(path, kPtx, header_points);
  result.stations = stations;
  result.station_origins_mm = std::move(origins);
  if (stations > 1) result.cloud.station = std::move(station_of_point);
  result.elapsed_ms = stopwatch.elapsedMs();
  return result;
}

}  // namespace towerscan::engine
