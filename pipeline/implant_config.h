#pragma once
// Implant parameter files: `family: NAME` and `parameters: {name_with_unit: {value, unit, lower,
// upper}}` (DESIGN.md), the shape `implant defaults` prints and `implant make` reads.
#include <filesystem>
#include <string>
#include <vector>

#include "mesh/implant/family.h"

namespace arthro::pipeline {

struct ImplantParameters {
  std::string family;
  std::vector<double> values;        ///< in the family's parameter order and units
  std::vector<double> lower, upper;  ///< bounds (a file may narrow the family's)
};

/// Reads a parameter file. A parameter may be a mapping {value, unit, lower, upper} (unit, if
/// given, must be the family's; bounds must lie within the family's) or a bare number;
/// parameters not given keep their defaults. Unknown names (with the nearest one suggested),
/// wrong types and out-of-bound values are InputErrors naming file, line and key; so are values
/// the family cannot make a solid of.
ImplantParameters read_implant_parameters(const std::filesystem::path& file);
ImplantParameters parse_implant_parameters(const std::string& text, const std::string& name);

/// The family's defaults in that shape, with each parameter's meaning as a comment.
std::string implant_defaults_yaml(const mesh::implant::Family& family);

}  // namespace arthro::pipeline
