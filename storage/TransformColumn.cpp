#include "storage/TransformColumn.h"

#include <array>
#include <cctype>
#include <charconv>
#include <stdexcept>
#include <system_error>

namespace towerscan::storage {

std::string transformColumn(const Transform& m) {
  std::string out = "[";
  for (int r = 0; r < 4; ++r) {
    out += r == 0 ? "[" : ",[";
    for (int c = 0; c < 4; ++c) {
      std::array<char, 32> buffer{};
      const auto [end, ec] = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                           m[static_cast<std::size_t>(4 * r + c)]);
      if (ec != std::errc()) throw std::runtime_error("cannot write a station transform");
      if (c > 0) out += ',';
      out.append(buffer.data(), end);
    }
    out += ']';
  }
  return out + "]";
}

Transform transformFromColumn(std::string_view text) {
  const auto refuse = [&]() -> Transform {
    throw std::runtime_error("stored station transform is not 4x4 numbers: " + std::string(text));
  };
  // The rows' brackets carry no information: 16 numbers in row-major order, between the
  // outer array's brackets.
  Transform numbers{};
  std::size_t count = 0;
  int depth = 0;
  const char* at = text.data();
  const char* const end = text.data() + text.size();
  bool want_number = false;
  bool closed = false;  // the outer array has ended
  while (at < end) {
    const char c = *at;
    if (std::isspace(static_cast<unsigned char>(c)) != 0) {
      ++at;
    } else if (c == '[') {
      if (closed || ++depth > 2) return refuse();
      want_number = true;
      ++at;
    } else if (c == ']') {
      if (--depth < 0) return refuse();
      closed = depth == 0;
      want_number = false;
      ++at;
    } else if (c == ',') {
      if (closed) return refuse();
      want_number = true;
      ++at;
    } else {
      if (!want_number || depth == 0 || count == numbers.size()) return refuse();
      const auto [next, ec] = std::from_chars(at, end, numbers[count]);
      if (ec != std::errc()) return refuse();
      ++count;
      want_number = false;
      at = next;
    }
  }
  if (!closed || count != numbers.size()) return refuse();
  return numbers;
}

}  // namespace towerscan::storage
