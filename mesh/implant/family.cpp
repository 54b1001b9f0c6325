#include "mesh/implant/family.h"

#include <cmath>

#include "common/error.h"
#include "common/number_text.h"
#include "common/sha256.h"

namespace arthro::mesh::implant {

const Family& distal_humerus_family();
const Family& radial_head_family();

namespace {

std::string number(double x) { return number_text(x); }

}  // namespace

std::vector<std::string> family_names() { return {"distal_humerus", "radial_head"}; }

const Family& family(const std::string& name) {
  if (name == "distal_humerus") return distal_humerus_family();
  if (name == "radial_head") return radial_head_family();
  throw InputError("unknown implant family '" + name + "' (known: distal_humerus, radial_head)");
}

std::vector<double> default_values(const Family& family) {
  std::vector<double> v;
  for (const Parameter& p : family.parameters()) v.push_back(p.value);
  return v;
}

int parameter_index(const Family& family, const std::string& name) {
  const auto params = family.parameters();
  for (std::size_t i = 0; i < params.size(); ++i)
    if (params[i].name == name) return static_cast<int>(i);
  return -1;
}

std::string parameter_text(const Family& family, const std::vector<double>& values) {
  std::string s = family.name() + "\n";
  const auto params = family.parameters();
  for (std::size_t i = 0; i < params.size() && i < values.size(); ++i) s += params[i].name + "=" + number(values[i]) + "\n";
  return s;
}

std::string parameter_hash(const Family& family, const std::vector<double>& values) { return sha256_hex(parameter_text(family, values)); }

void check_bounds(const Family& family, const std::vector<double>& values) {
  const auto params = family.parameters();
  if (values.size() != params.size())
    throw InputError(family.name() + ": expected " + std::to_string(params.size()) + " parameter values, got " + std::to_string(values.size()));
  for (std::size_t i = 0; i < params.size(); ++i) {
    const Parameter& p = params[i];
    if (!std::isfinite(values[i])) throw InputError(family.name() + ": parameter " + p.name + " is " + number(values[i]));
    if (values[i] < p.lower || values[i] > p.upper)
      throw InputError(family.name() + ": parameter " + p.name + " = " + number(values[i]) + " " + p.unit + " is outside its bounds [" + number(p.lower) +
                       ", " + number(p.upper) + "]");
  }
}

}  // namespace arthro::mesh::implant
