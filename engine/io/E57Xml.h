#pragma once
/// The small XML parser of the E57 reader (internal to engine/io): elements, attributes,
/// text, CDATA, comments, the five predefined entities and character references; no DTD.

#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace towerscan::engine::e57_detail {

struct XmlNode {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string text;
  std::vector<XmlNode> children;

  [[nodiscard]] const XmlNode* child(std::string_view wanted) const {
    for (const XmlNode& c : children) {
      if (c.name == wanted) return &c;
    }
    return nullptr;
  }
  [[nodiscard]] const std::string* attribute(std::string_view wanted) const {
    for (const auto& [key, value] : attributes) {
      if (key == wanted) return &value;
    }
    return nullptr;
  }
  [[nodiscard]] std::string_view type() const {
    const std::string* t = attribute("type");
    return t == nullptr ? std::string_view{} : std::string_view(*t);
  }
};

/// What is wrong with the XML, and the byte where the parser found it.
struct XmlError {
  std::string why;
  std::size_t offset;
};

/// The document's root element; throws XmlError for text that is not well-formed XML
/// or nests elements deeper than 64.
[[nodiscard]] XmlNode parseXmlDocument(std::string_view text);

}  // namespace towerscan::engine::e57_detail
