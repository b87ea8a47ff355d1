#include "engine/io/E57Xml.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <string>
#include <system_error>

namespace towerscan::engine::e57_detail {
namespace {

constexpr int kMaxXmlDepth = 64;

class XmlParser {
 public:
  explicit XmlParser(std::string_view text) : text_(text) {}

  XmlNode document() {
    skipMisc();
    if (!startsWith("<")) fail("no root element");
    XmlNode root = element(0);
    skipMisc();
    if (pos_ != text_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const { throw XmlError{why, pos_}; }
  [[nodiscard]] bool startsWith(std::string_view s) const {
    return text_.substr(pos_, s.size()) == s;
  }
  void skipSpace() {
    while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t' ||
                                   text_[pos_] == '\n' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }
  /// Moves past the next `end`; fails if there is none.
  std::string_view skipPast(std::string_view end, const char* what) {
    const std::size_t found = text_.find(end, pos_);
    if (found == std::string_view::npos) fail(std::string("unterminated ") + what);
    const std::string_view inside = text_.substr(pos_, found - pos_);
    pos_ = found + end.size();
    return inside;
  }
  /// Whitespace, the declaration, comments and a DOCTYPE, outside the root element.
  void skipMisc() {
    while (true) {
      skipSpace();
      if (startsWith("<?")) {
        skipPast("?>", "processing instruction");
      } else if (startsWith("<!--")) {
        skipPast("-->", "comment");
      } else if (startsWith("<!DOCTYPE")) {
        skipPast(">", "DOCTYPE");
      } else {
        return;
      }
    }
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == ':' || c == '-' ||
            c == '.' || static_cast<unsigned char>(c) >= 0x80)) {
        break;
      }
      ++pos_;
    }
    if (pos_ == start) fail("expected a name");
    return std::string(text_.substr(start, pos_ - start));
  }
  /// Appends `raw` with its entities replaced.
  void decode(std::string_view raw, std::string& out) {
    std::size_t i = 0;
    while (i < raw.size()) {
      const std::size_t amp = raw.find('&', i);
      out.append(raw.substr(i, amp == std::string_view::npos ? raw.size() - i : amp - i));
      if (amp == std::string_view::npos) return;
      const std::size_t semi = raw.find(';', amp);
      if (semi == std::string_view::npos) fail("an '&' without ';'");
      const std::string_view entity = raw.substr(amp + 1, semi - amp - 1);
      if (entity == "lt") {
        out += '<';
      } else if (entity == "gt") {
        out += '>';
      } else if (entity == "amp") {
        out += '&';
      } else if (entity == "quot") {
        out += '"';
      } else if (entity == "apos") {
        out += '\'';
      } else if (entity.size() > 1 && entity[0] == '#') {
        appendCodePoint(entity.substr(1), out);
      } else {
        fail("unknown entity &" + std::string(entity) + ";");
      }
      i = semi + 1;
    }
  }
  void appendCodePoint(std::string_view digits, std::string& out) {
    const bool hex = digits[0] == 'x';
    if (hex) digits.remove_prefix(1);
    std::uint32_t cp = 0;
    const auto [ptr, ec] =
        std::from_chars(digits.data(), digits.data() + digits.size(), cp, hex ? 16 : 10);
    if (ec != std::errc{} || ptr != digits.data() + digits.size() || cp > 0x10FFFF) {
      fail("bad character reference");
    }
    const auto byte = [&out](std::uint32_t b) { out += static_cast<char>(b); };
    if (cp < 0x80) {
      byte(cp);
    } else if (cp < 0x800) {
      byte(0xC0 | (cp >> 6));
      byte(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      byte(0xE0 | (cp >> 12));
      byte(0x80 | ((cp >> 6) & 0x3F));
      byte(0x80 | (cp & 0x3F));
    } else {
      byte(0xF0 | (cp >> 18));
      byte(0x80 | ((cp >> 12) & 0x3F));
      byte(0x80 | ((cp >> 6) & 0x3F));
      byte(0x80 | (cp & 0x3F));
    }
  }

  XmlNode element(int depth) {
    if (depth > kMaxXmlDepth) fail("elements nested deeper than " + std::to_string(kMaxXmlDepth));
    ++pos_;  // '<'
    XmlNode node;
    node.name = name();
    while (true) {
      skipSpace();
      if (startsWith("/>")) {
        pos_ += 2;
        return node;
      }
      if (startsWith(">")) {
        ++pos_;
        break;
      }
      std::string key = name();
      skipSpace();
      if (!startsWith("=")) fail("attribute " + key + " of <" + node.name + "> has no value");
      ++pos_;
      skipSpace();
      if (pos_ >= text_.size() || (text_[pos_] != '"' && text_[pos_] != '\'')) {
        fail("attribute " + key + " of <" + node.name + "> is not quoted");
      }
      const char quote = text_[pos_++];
      const std::size_t end = text_.find(quote, pos_);
      if (end == std::string_view::npos) fail("unterminated attribute value");
      std::string value;
      decode(text_.substr(pos_, end - pos_), value);
      pos_ = end + 1;
      node.attributes.emplace_back(std::move(key), std::move(value));
    }
    while (true) {
      if (pos_ >= text_.size()) fail("<" + node.name + "> is not closed");
      if (startsWith("</")) {
        pos_ += 2;
        const std::string closing = name();
        if (closing != node.name) fail("</" + closing + "> closes <" + node.name + ">");
        skipSpace();
        if (!startsWith(">")) fail("expected '>' after </" + closing);
        ++pos_;
        return node;
      }
      if (startsWith("<![CDATA[")) {
        pos_ += 9;
        node.text.append(skipPast("]]>", "CDATA section"));
      } else if (startsWith("<!--")) {
        skipPast("-->", "comment");
      } else if (startsWith("<?")) {
        skipPast("?>", "processing instruction");
      } else if (startsWith("<")) {
        node.children.push_back(element(depth + 1));
      } else {
        const std::size_t end = std::min(text_.find('<', pos_), text_.size());
        decode(text_.substr(pos_, end - pos_), node.text);
        pos_ = end;
      }
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
};

}  // namespace

XmlNode parseXmlDocument(std::string_view text) {
  return XmlParser(text).document();
}

}  // namespace towerscan::engine::e57_detail
