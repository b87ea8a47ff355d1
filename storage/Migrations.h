#pragma once
/// The numbered schema migrations, oldest first. Never edit one that has shipped:
/// add the next number instead.

#include <span>
#include <string_view>

namespace towerscan::storage {

struct Migration {
  int version;
  std::string_view sql;
};

[[nodiscard]] std::span<const Migration> migrations();

}  // namespace towerscan::storage
