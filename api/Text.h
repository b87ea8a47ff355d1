#pragma once
/// Small text helpers for request parsing: percent-decoding, UTF-8 and name checks.

#include <optional>
#include <string>
#include <string_view>

namespace towerscan::api {

/// Decodes %XX escapes (and nothing else); nullopt for a malformed escape.
[[nodiscard]] std::optional<std::string> percentDecode(std::string_view text);

/// True when `text` is well-formed UTF-8 (no overlongs, no surrogates).
[[nodiscard]] bool isValidUtf8(std::string_view text);

/// Why `value` is not acceptable as a tower or segment name ("" when it is): required,
/// at most 200 bytes, valid UTF-8, no control characters, at least one character that is not
/// a space, zero-width character or direction mark. Any other character is fine:
/// names are only ever stored and compared, never used as paths.
[[nodiscard]] std::string nameProblem(std::string_view field,
                                      const std::optional<std::string>& value);

/// The deepest nesting of arrays and objects in a JSON text (strings skipped), so that
/// hostile bodies are refused before the recursive parser sees them.
[[nodiscard]] int jsonDepth(std::string_view text);

/// Now, UTC, as the records are dated: 2026-12-22T07:40:00Z.
[[nodiscard]] std::string utcNow();

}  // namespace towerscan::api
