#pragma once
// Small parsing helpers shared by the file readers of mesh/. Not a public header.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace arthro::mesh::internal {

/// Largest file a reader accepts, and the bound on what a header may announce. A header that
/// promises more elements than the bytes left could hold is refused before allocating.

/// Reads a whole file; InputError if missing, unreadable, empty or over the input limit (common/read_file.h).
std::string read_file_bytes(const std::filesystem::path& path);

/// Walks text line by line, keeping the 1-based line number for error messages.
class LineCursor {
 public:
  LineCursor(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}
  /// Next line without its terminator ('\n', "\r\n" or '\r'); false at the end.
  bool next(std::string_view& line);
  int line_number() const { return line_; }
  const std::string& file() const { return file_; }
  std::size_t offset() const { return pos_; }
  std::string_view rest() const { return text_.substr(pos_); }
  /// Throws InputError "FILE:line N: message".
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

/// Splits on spaces, tabs and commas-free whitespace.
std::vector<std::string_view> split_whitespace(std::string_view line);

/// Parses a finite double; throws through `cursor.fail` naming `what` and the text otherwise
/// (NaN and inf are rejected: they are never valid coordinates).
double parse_finite(std::string_view token, const LineCursor& cursor, const char* what);
/// Whether a number read as a double (a float-typed PLY list, a VTP DataArray of any type) is a
/// whole number in the 32-bit index range, so it can be cast to an index without overflow.
inline bool whole_int32(double v) { return v >= -2147483648.0 && v <= 2147483647.0 && v == std::floor(v); }
/// Parses a non-negative integer no larger than `max`.
std::int64_t parse_count(std::string_view token, const LineCursor& cursor, const char* what,
                         std::int64_t max);

std::string trim(std::string_view text);

/// Text from a file for a message: non-printable bytes as \xHH, at most 60 characters.
std::string printable_text(std::string_view text);

}  // namespace arthro::mesh::internal
