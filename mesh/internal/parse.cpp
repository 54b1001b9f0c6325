#include <cstdio>
#include "mesh/internal/parse.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>

#include "common/error.h"
#include "common/read_file.h"

namespace arthro::mesh::internal {

std::string read_file_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(path.string(), "", "no such file (or not a regular file)");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw InputError(path.string(), "", "cannot read size: " + ec.message());
  if (size == 0) throw InputError(path.string(), "", "file is empty");
  check_input_bytes(size, path.string(), "the file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot open for reading");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (!in) throw InputError(path.string(), "", "read failed");
  return bytes;
}

bool LineCursor::next(std::string_view& line) {
  if (pos_ >= text_.size()) return false;
  std::size_t end = text_.find_first_of("\r\n", pos_);
  if (end == std::string_view::npos) end = text_.size();
  line = text_.substr(pos_, end - pos_);
  pos_ = end;
  if (pos_ < text_.size() && text_[pos_] == '\r') ++pos_;
  if (pos_ < text_.size() && text_[pos_] == '\n') ++pos_;
  ++line_;
  return true;
}

void LineCursor::fail(const std::string& message) const {
  throw InputError(file_, "line " + std::to_string(line_), message);
}

std::vector<std::string_view> split_whitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\v' || line[i] == '\f')) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !(line[j] == ' ' || line[j] == '\t' || line[j] == '\v' || line[j] == '\f')) ++j;
    tokens.push_back(line.substr(i, j - i));
    i = j;
  }
  return tokens;
}

double parse_finite(std::string_view token, const LineCursor& cursor, const char* what) {
  double value = 0.0;
  const char* begin = token.data();
  const char* end = token.data() + token.size();
  if (begin != end && *begin == '+') ++begin;
  auto [ptr, ec] = std::from_chars(begin, end, value);
  if (ec != std::errc() || ptr != end)
    cursor.fail(std::string("expected a number for ") + what + ", got '" + std::string(token) + "'");
  if (!std::isfinite(value))
    cursor.fail(std::string(what) + " is not finite: '" + std::string(token) + "'");
  return value;
}

std::int64_t parse_count(std::string_view token, const LineCursor& cursor, const char* what,
                         std::int64_t max) {
  std::int64_t value = 0;
  auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || value < 0)
    cursor.fail(std::string("expected a non-negative integer for ") + what + ", got '" + std::string(token) + "'");
  if (value > max)
    cursor.fail(std::string(what) + " = " + std::to_string(value) + " is more than the file could hold (" +
                std::to_string(max) + ")");
  return value;
}

std::string trim(std::string_view text) {
  constexpr const char* kSpace = " \t\r\n\v\f";  // the same set split_whitespace splits on
  std::size_t b = text.find_first_not_of(kSpace);
  if (b == std::string_view::npos) return {};
  std::size_t e = text.find_last_not_of(kSpace);
  return std::string(text.substr(b, e - b + 1));
}

std::string printable_text(std::string_view line) {
  std::string out;
  for (char c : line.substr(0, 60)) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 32 && u < 127) {
      out += c;
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", u);
      out += hex;
    }
  }
  return line.size() > 60 ? out + "..." : out;
}

}  // namespace arthro::mesh::internal
