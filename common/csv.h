#pragma once
// Reading small CSV tables (parameter tables, calibration tables, session lists): a header row,
// comma-separated fields, optional double quotes, '#' comment lines. Errors name file and line.
#include <filesystem>
#include <string>
#include <vector>

namespace arthro {

struct CsvTable {
  std::string file;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  ///< file line of each row (1-based), for messages

  /// Column index of `name`, or -1.
  int column(const std::string& name) const;
  /// The number in row r, column c. InputError "FILE:line N: column 'x': 'abc' is not a number".
  double number(std::size_t r, int c) const;
};

/// InputError when the file is missing, empty, has no header, or a row's field count differs.
CsvTable read_csv(const std::filesystem::path& path);
CsvTable parse_csv(const std::string& text, const std::string& name);

}  // namespace arthro
