#include "pipeline/parameter_table.h"

#include <cctype>
#include <cmath>
#include <map>

#include "common/csv.h"
#include "common/error.h"
#include "pipeline/config.h"

namespace arthro::pipeline {

namespace {

bool safe_file_name(const std::string& name) {
  if (name.empty() || name == "." || name == ".." || name.size() > 200) return false;
  for (const char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) return false;
  return true;
}

}  // namespace

ParameterTable read_parameter_table(const std::string& file, const mesh::implant::Family& family, const std::vector<double>& base) {
  const CsvTable table = read_csv(file);
  const auto params = family.parameters();
  std::vector<std::string> known{"name"};
  for (const auto& p : params) known.push_back(p.name);
  ParameterTable out;
  std::vector<int> parameter_of_column(table.header.size(), -1);
  int name_column = -1;
  for (std::size_t c = 0; c < table.header.size(); ++c) {
    const std::string& h = table.header[c];
    if (h == "name") { name_column = static_cast<int>(c); continue; }
    const int i = mesh::implant::parameter_index(family, h);
    if (i < 0) throw InputError(file, "line 1", "column '" + h + "': " + unknown_key_message(h, known, "") + " (" + family.name() + " parameters)");
    for (std::size_t d = 0; d < c; ++d)
      if (table.header[d] == h) throw InputError(file, "line 1", "column '" + h + "' appears twice");
    parameter_of_column[c] = i;
    out.columns.push_back(h);
  }
  if (table.rows.empty()) throw InputError(file, "line 2", "the table has a header but no rows");
  std::map<std::string, int> seen;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    ParameterRow row;
    row.line = table.lines[r];
    const std::string where = "line " + std::to_string(row.line);
    row.name = name_column >= 0 ? table.rows[r][static_cast<std::size_t>(name_column)] : "variant_" + std::to_string(r + 1);
    if (!safe_file_name(row.name))
      throw InputError(file, where, "column 'name': '" + row.name + "' is not a file name (letters, digits, _ - . only)");
    if (const auto [it, fresh] = seen.emplace(row.name, row.line); !fresh)
      throw InputError(file, where, "column 'name': '" + row.name + "' is also the name on line " + std::to_string(it->second));
    row.values = base;
    for (std::size_t c = 0; c < table.header.size(); ++c) {
      if (parameter_of_column[c] < 0) continue;
      const double x = table.number(r, static_cast<int>(c));
      if (!std::isfinite(x)) throw InputError(file, where, "column '" + table.header[c] + "': value is not finite");
      row.values[static_cast<std::size_t>(parameter_of_column[c])] = x;
    }
    try {
      family.check(row.values);
    } catch (const InputError& e) {
      throw InputError(file, where, e.what());
    }
    out.rows.push_back(std::move(row));
  }
  return out;
}


}  // namespace arthro::pipeline
