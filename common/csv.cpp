#include "common/csv.h"

#include <cmath>
#include <sstream>

#include "common/error.h"
#include "common/read_file.h"

namespace arthro {

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> fields(const std::string& line, const std::string& file, int line_no) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cur += '"', ++i;
      else if (c == '"') quoted = false;
      else cur += c;
    } else if (c == '"' && trim(cur).empty()) {
      quoted = was_quoted = true;
      cur.clear();
    } else if (c == ',') {
      out.push_back(was_quoted ? cur : trim(cur));
      cur.clear();
      was_quoted = false;
    } else {
      cur += c;
    }
  }
  if (quoted) throw InputError(file, "line " + std::to_string(line_no), "unterminated quoted field");
  out.push_back(was_quoted ? cur : trim(cur));
  return out;
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

double CsvTable::number(std::size_t r, int c) const {
  const std::string& s = rows.at(r).at(static_cast<std::size_t>(c));
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v))
    throw InputError(file, "line " + std::to_string(lines.at(r)), "column '" + header.at(static_cast<std::size_t>(c)) + "': '" + s + "' is not a finite number");
  return v;
}

CsvTable parse_csv(const std::string& text, const std::string& name) {
  CsvTable t;
  t.file = name;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty() || trim(line)[0] == '#') continue;
    auto f = fields(line, name, line_no);
    if (t.header.empty()) {
      for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i].empty()) throw InputError(name, "line " + std::to_string(line_no), "header column " + std::to_string(i + 1) + " has no name");
        for (std::size_t j = 0; j < i; ++j)
          if (f[j] == f[i]) throw InputError(name, "line " + std::to_string(line_no), "header column '" + f[i] + "' appears twice");
      }
      t.header = std::move(f);
      continue;
    }
    if (f.size() != t.header.size())
      throw InputError(name, "line " + std::to_string(line_no), std::to_string(f.size()) + " fields, but the header has " + std::to_string(t.header.size()));
    t.rows.push_back(std::move(f));
    t.lines.push_back(line_no);
  }
  if (t.header.empty()) throw InputError(name, "", "empty table: no header row");
  return t;
}

CsvTable read_csv(const std::filesystem::path& path) {
  return parse_csv(read_file(path, "table"), path.string());
}

}  // namespace arthro
