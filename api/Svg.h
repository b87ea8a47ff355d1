#pragma once
/// A small SVG writer: the pictures are text, so no library is needed. Every piece of
/// text and every attribute value goes through xmlEscape.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace towerscan::api {

/// Escapes &, <, >, " and ' and replaces bytes XML 1.0 forbids (control characters,
/// invalid UTF-8) with U+FFFD, so client-supplied names cannot break the document.
[[nodiscard]] std::string xmlEscape(std::string_view text);

/// A number with `decimals` digits after the point, never "-0.0".
[[nodiscard]] std::string fixed(double value, int decimals);

/// The pieces joined into one string. (GCC 12 at -O3 warns falsely, -Wrestrict, on
/// "literal" + a temporary std::string.)
template <typename... Pieces>
[[nodiscard]] std::string concat(const Pieces&... pieces) {
  std::string out;
  (out.append(std::string_view(pieces)), ...);
  return out;
}

/// Attributes in the order given: {name, value}; values are escaped on output.
using SvgAttributes = std::vector<std::pair<std::string, std::string>>;

/// Builds one SVG document element by element. Not thread-safe.
class SvgWriter {
 public:
  /// An SVG of width × height px with a white background.
  SvgWriter(double width_px, double height_px, std::string_view title);

  /// Opens <name attributes…>; close() ends it.
  void open(std::string_view name, const SvgAttributes& attributes = {});
  void close();
  /// An empty element <name attributes…/>.
  void element(std::string_view name, const SvgAttributes& attributes);
  /// <text x y attributes…>content</text>.
  void text(double x_px, double y_px, std::string_view content,
            const SvgAttributes& attributes = {});
  /// The finished document; closes what is still open.
  [[nodiscard]] std::string finish();

 private:
  void attributes(const SvgAttributes& attributes);

  std::string out_;
  std::vector<std::string> open_;
};

}  // namespace towerscan::api
