#pragma once
// Parameter tables (CSV): a header of a family's parameter names (units in the names) and an
// optional `name` column, one row per variant — what `export batch` makes parts of and
// `sweep` simulates.
#include <string>
#include <vector>

#include "mesh/implant/family.h"

namespace arthro::pipeline {

struct ParameterRow {
  std::string name;            ///< the name column, else variant_N
  int line = 0;                ///< file line (messages)
  std::vector<double> values;  ///< every parameter, in the family's order
};

struct ParameterTable {
  std::vector<std::string> columns;  ///< the parameter columns, in file order
  std::vector<ParameterRow> rows;
};

/// Reads and checks the whole table before anything is made; parameters without a column keep
/// `base`. InputError naming file and line: an unknown column (nearest parameter suggested), a
/// column twice, no rows, a value that is not a finite number, a name that is not a safe file
/// name or repeats, a row the family cannot make.
ParameterTable read_parameter_table(const std::string& file, const mesh::implant::Family& family, const std::vector<double>& base);

}  // namespace arthro::pipeline
