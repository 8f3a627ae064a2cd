#pragma once
/// @file
/// Where a value stands in a JSON text, for error messages that name the line and the
/// field: nlohmann::json keeps no positions, so a semantic error found while walking
/// the parsed document (a JSON pointer such as "/pushes/0/duration_s") gets its line
/// and column from this small scanner of the same text. Shared by every JSON reader
/// of the project (firmware configuration, simulator scenarios, bus maps), none of
/// which should carry its own copy. Not RT code (allocates); no dependencies.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace stride::json_position {

/// Byte offset of every value of a JSON text, by JSON pointer (RFC 6901 escaping of
/// keys: "~" -> "~0", "/" -> "~1"). Meant for text a JSON parser has already accepted;
/// on malformed text it stops early without reading out of bounds.
class PositionIndex {
 public:
  /// Scans `text` (kept by reference: it must outlive the index).
  explicit PositionIndex(const std::string& text);
  /// Offset of the value at `pointer`, or of its nearest existing ancestor (a missing
  /// field points at its parent object); 0 for the root or nothing known.
  [[nodiscard]] std::size_t offset(const std::string& pointer) const;
  /// Offset of the key of the member at `pointer` (its opening quote); falls back to
  /// offset(pointer) for array elements, the root and unknown pointers.
  [[nodiscard]] std::size_t keyOffset(const std::string& pointer) const;
  /// Offset of the n-th key of the text (0-based, in text order: the order a parser
  /// meets them, duplicates included), or 0 past the last.
  [[nodiscard]] std::size_t nthKeyOffset(std::size_t n) const;

 private:
  void ws();
  std::string str();
  void value(const std::string& pointer, int depth);
  const std::string& t_;
  std::size_t i_ = 0;
  std::map<std::string, std::size_t> pos_;
  std::map<std::string, std::size_t> key_pos_;
  std::vector<std::size_t> key_order_;
};

/// 1-based line and column of byte `offset` in `text` (an offset past the end counts
/// as the end).
void line_column(const std::string& text, std::size_t offset, int& line, int& column);
/// 1-based line of byte `offset` in `text`.
[[nodiscard]] int line_of(const std::string& text, std::size_t offset);
/// One JSON-pointer reference token for `key` (RFC 6901: '~' as "~0", '/' as "~1").
[[nodiscard]] std::string escape_pointer_token(const std::string& key);

}  // namespace stride::json_position
