#pragma once
/// Reading the SVG pictures in tests: a small XML well-formedness check and the text or
/// opening tag of the element with a given id.

#include <gtest/gtest.h>

#include <cctype>
#include <string>
#include <string_view>
#include <vector>

namespace towerscan::testing {

namespace detail {

inline bool isNameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '_' || c == ':' ||
         c == '.';
}

// Entity references: the five predefined ones and numeric ones; a bare '&' is an error.
inline bool entitiesOk(std::string_view text) {
  for (std::size_t at = text.find('&'); at != std::string_view::npos; at = text.find('&', at + 1)) {
    const std::size_t end = text.find(';', at);
    if (end == std::string_view::npos) return false;
    const std::string_view name = text.substr(at + 1, end - at - 1);
    if (name == "amp" || name == "lt" || name == "gt" || name == "quot" || name == "apos") continue;
    if (name.size() < 2 || name[0] != '#') return false;
    for (std::size_t i = 1; i < name.size(); ++i) {
      if (std::isxdigit(static_cast<unsigned char>(name[i])) == 0 && !(i == 1 && name[i] == 'x'))
        return false;
    }
  }
  return true;
}

}  // namespace detail

/// Balanced, properly nested tags under one root; quoted attributes; valid entity
/// references; no '<' in text or attribute values; an optional <?xml …?> declaration.
inline ::testing::AssertionResult wellFormedXml(std::string_view xml) {
  const auto failure = [&](std::size_t at, const std::string& why) {
    return ::testing::AssertionFailure()
           << why << " at byte " << at << ": " << std::string(xml.substr(at, 60));
  };
  std::size_t i = 0;
  if (xml.substr(0, 5) == "<?xml") {
    i = xml.find("?>");
    if (i == std::string_view::npos) return failure(0, "unterminated declaration");
    i += 2;
  }
  std::vector<std::string> open;
  int roots = 0;
  while (i < xml.size()) {
    const std::size_t lt = xml.find('<', i);
    const std::string_view text = xml.substr(i, lt == std::string_view::npos ? xml.npos : lt - i);
    if (!detail::entitiesOk(text)) return failure(i, "bad entity in text");
    if (open.empty() && text.find_first_not_of(" \t\r\n") != std::string_view::npos)
      return failure(i, "text outside the root");
    if (lt == std::string_view::npos) break;
    i = lt + 1;
    if (xml.substr(i, 3) == "!--") {
      const std::size_t end = xml.find("-->", i);
      if (end == std::string_view::npos) return failure(lt, "unterminated comment");
      i = end + 3;
      continue;
    }
    const bool closing = i < xml.size() && xml[i] == '/';
    if (closing) ++i;
    const std::size_t name_start = i;
    while (i < xml.size() && detail::isNameChar(xml[i])) ++i;
    const std::string name(xml.substr(name_start, i - name_start));
    if (name.empty()) return failure(lt, "tag without a name");
    if (closing) {
      while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i])) != 0) ++i;
      if (i >= xml.size() || xml[i] != '>') return failure(lt, "malformed closing tag");
      if (open.empty() || open.back() != name) return failure(lt, "mismatched </" + name + ">");
      open.pop_back();
      ++i;
      continue;
    }
    if (open.empty() && ++roots > 1) return failure(lt, "a second root element");
    while (true) {
      while (i < xml.size() && std::isspace(static_cast<unsigned char>(xml[i])) != 0) ++i;
      if (i >= xml.size()) return failure(lt, "unterminated tag");
      if (xml[i] == '>') {
        open.push_back(name);
        ++i;
        break;
      }
      if (xml.substr(i, 2) == "/>") {
        i += 2;
        break;
      }
      const std::size_t attr = i;
      while (i < xml.size() && detail::isNameChar(xml[i])) ++i;
      if (i == attr || i + 1 >= xml.size() || xml[i] != '=' || xml[i + 1] != '"')
        return failure(attr, "attribute without a quoted value");
      const std::size_t end = xml.find('"', i + 2);
      if (end == std::string_view::npos) return failure(attr, "unterminated attribute");
      const std::string_view value = xml.substr(i + 2, end - i - 2);
      if (value.find('<') != std::string_view::npos || !detail::entitiesOk(value))
        return failure(attr, "bad attribute value");
      i = end + 1;
    }
  }
  if (!open.empty()) return ::testing::AssertionFailure() << "<" << open.back() << "> not closed";
  if (roots != 1) return ::testing::AssertionFailure() << "no root element";
  return ::testing::AssertionSuccess();
}

/// The opening tag of the element whose id is `id` ("" when there is none).
inline std::string openTag(const std::string& svg, const std::string& id) {
  const std::size_t at = svg.find("id=\"" + id + "\"");
  if (at == std::string::npos) return {};
  const std::size_t start = svg.rfind('<', at);
  return svg.substr(start, svg.find('>', at) - start + 1);
}

/// The escaped text content of the element whose id is `id` (up to its first child or end).
inline std::string elementText(const std::string& svg, const std::string& id) {
  const std::size_t at = svg.find("id=\"" + id + "\"");
  if (at == std::string::npos) return {};
  const std::size_t start = svg.find('>', at) + 1;
  return svg.substr(start, svg.find('<', start) - start);
}

}  // namespace towerscan::testing
