#include "pipeline/implant_config.h"


#include "common/number_text.h"
#include "common/read_file.h"
#include "pipeline/internal/yaml_reader.h"

namespace arthro::pipeline {

namespace {

using internal::Reader;

std::string number(double x) { return number_text(x); }

}  // namespace

namespace {
ImplantParameters parse_parameters(const YAML::Node& root, const std::string& name);
}  // namespace

ImplantParameters parse_implant_parameters(const std::string& text, const std::string& name) {
  const YAML::Node root = internal::load_yaml(text, name);
  if (!root || root.IsNull()) throw InputError(name, "line 1", "empty parameter file: expected 'family:' and 'parameters:'");
  return internal::guard_yaml(name, [&] { return parse_parameters(root, name); });
}

namespace {

ImplantParameters parse_parameters(const YAML::Node& root, const std::string& name) {
  Reader top(root, name, "");
  ImplantParameters out;
  out.family = top.required_text("family");
  const mesh::implant::Family* family = nullptr;
  try {
    family = &mesh::implant::family(out.family);
  } catch (const InputError& e) {
    top.fail(top.raw("family"), "family", e.what());
  }
  const auto params = family->parameters();
  for (const auto& p : params) {
    out.values.push_back(p.value);
    out.lower.push_back(p.lower);
    out.upper.push_back(p.upper);
  }
  Reader section = top.child("parameters");
  for (std::size_t i = 0; i < params.size(); ++i) {
    const auto& p = params[i];
    if (!section.has(p.name.c_str())) continue;
    const YAML::Node node = section.raw(p.name.c_str());
    if (node.IsScalar()) {
      out.values[i] = section.number(p.name.c_str(), p.value, p.lower, p.upper);
      continue;
    }
    Reader item = section.child(p.name.c_str());
    const std::string unit = item.text("unit", p.unit);
    if (unit != p.unit) item.fail(item.raw("unit"), "unit", "this parameter is in " + p.unit + ", got '" + unit + "' (convert the value)");
    out.lower[i] = item.number("lower", p.lower, p.lower, p.upper);
    out.upper[i] = item.number("upper", p.upper, out.lower[i], p.upper);
    out.values[i] = item.number("value", p.value, out.lower[i], out.upper[i]);
    item.done();
  }
  section.done();
  top.done();
  try {
    family->check(out.values);
  } catch (const InputError& e) {
    throw InputError(name, "", e.what());
  }
  return out;
}

}  // namespace

ImplantParameters read_implant_parameters(const std::filesystem::path& file) {
  return parse_implant_parameters(read_file(file, "parameter file"), file.string());
}

std::string implant_defaults_yaml(const mesh::implant::Family& family) {
  std::string s = "# " + family.description() + "\nfamily: " + family.name() + "\nparameters:\n";
  for (const auto& p : family.parameters())
    s += "  " + p.name + ": {value: " + number(p.value) + ", unit: " + p.unit + ", lower: " + number(p.lower) + ", upper: " + number(p.upper) +
         "}  # " + p.meaning + "\n";
  return s;
}

}  // namespace arthro::pipeline
