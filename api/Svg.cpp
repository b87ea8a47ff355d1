#include "api/Svg.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

namespace towerscan::api {
namespace {

constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD

// Length of the well-formed UTF-8 sequence at text[i] encoding a character XML 1.0
// allows; 0 when there is none.
std::size_t xmlCharLength(std::string_view text, std::size_t i) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[i + k]); };
  const unsigned char b0 = byte(0);
  if (b0 < 0x80) return (b0 >= 0x20 || b0 == 0x09 || b0 == 0x0A || b0 == 0x0D) ? 1 : 0;
  std::size_t length = 0;
  std::uint32_t cp = 0;
  if ((b0 & 0xE0) == 0xC0) {
    length = 2;
    cp = b0 & 0x1Fu;
  } else if ((b0 & 0xF0) == 0xE0) {
    length = 3;
    cp = b0 & 0x0Fu;
  } else if ((b0 & 0xF8) == 0xF0) {
    length = 4;
    cp = b0 & 0x07u;
  } else {
    return 0;
  }
  if (i + length > text.size()) return 0;
  for (std::size_t k = 1; k < length; ++k) {
    if ((byte(k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(k) & 0x3Fu);
  }
  constexpr std::uint32_t kMinimum[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMinimum[length] || cp > 0x10FFFF) return 0;
  if (cp >= 0xD800 && cp <= 0xDFFF) return 0;
  if (cp == 0xFFFE || cp == 0xFFFF) return 0;
  return length;
}

}  // namespace

std::string xmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const std::size_t length = xmlCharLength(text, i);
    if (length == 0) {
      out += kReplacement;
      ++i;
      continue;
    }
    switch (text[i]) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out.append(text.substr(i, length));
    }
    i += length;
  }
  return out;
}

std::string fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "0";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  std::string out = text;
  // "-0.0" reads as a sign that is not there.
  if (out.front() == '-' && out.find_first_not_of("-0.") == std::string::npos) out.erase(0, 1);
  return out;
}

SvgWriter::SvgWriter(double width_px, double height_px, std::string_view title) {
  const std::string w = fixed(width_px, 0);
  const std::string h = fixed(height_px, 0);
  out_ = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  open("svg", {{"xmlns", "http://www.w3.org/2000/svg"},
               {"width", w},
               {"height", h},
               {"viewBox", concat("0 0 ", w, " ", h)},
               {"font-family", "DejaVu Sans, Arial, sans-serif"},
               {"font-size", "13"}});
  open("title");
  out_ += xmlEscape(title);
  close();
  element("rect", {{"width", w}, {"height", h}, {"fill", "#ffffff"}});
}

void SvgWriter::attributes(const SvgAttributes& attributes) {
  for (const auto& [name, value] : attributes)
    out_ += concat(" ", name, "=\"", xmlEscape(value), "\"");
}

void SvgWriter::open(std::string_view name, const SvgAttributes& attributes) {
  out_ += "<";
  out_ += name;
  this->attributes(attributes);
  out_ += ">";
  if (name != "title") out_ += "\n";
  open_.emplace_back(name);
}

void SvgWriter::close() {
  if (open_.empty()) return;
  out_ += concat("</", open_.back(), ">\n");
  open_.pop_back();
}

void SvgWriter::element(std::string_view name, const SvgAttributes& attributes) {
  out_ += "<";
  out_ += name;
  this->attributes(attributes);
  out_ += "/>\n";
}

void SvgWriter::text(double x_px, double y_px, std::string_view content,
                     const SvgAttributes& attributes) {
  out_ += concat("<text x=\"", fixed(x_px, 1), "\" y=\"", fixed(y_px, 1), "\"");
  this->attributes(attributes);
  out_ += ">";
  out_ += xmlEscape(content);
  out_ += "</text>\n";
}

std::string SvgWriter::finish() {
  while (!open_.empty()) close();
  return std::move(out_);
}

}  // namespace towerscan::api
