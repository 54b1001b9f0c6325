#include "pipeline/internal/study.h"

#include <charconv>
#include <cstdio>
#include <limits>

#include "common/error.h"
#include "common/number_text.h"
#include "common/read_file.h"
#include "common/atomic_file.h"
#include "common/sha256.h"
#include "common/version.h"
#include "mesh/mesh_io.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/joint_config.h"
#include "pipeline/report.h"

namespace arthro::pipeline::internal {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string> kTerms{"cost",          "cor_rms_mm",       "rom_deficit_deg",      "laxity_excess_deg",  "penetration_excess_mm",
                                      "seat_mm",       "extension_deg",    "flexion_deg",          "valgus_range_deg",   "laxity_30_deg",
                                      "laxity_90_deg", "peak_contact_force_N", "max_penetration_mm", "tracking_rms_mm", "orientation_rms_deg"};

void say(Verbosity verbosity, const std::string& text) {
  if (verbosity != Verbosity::quiet) std::fprintf(stderr, "%s\n", text.c_str());
}

double parse_exact(const std::string& text, const std::string& where) {
  if (text == "nan") return std::numeric_limits<double>::quiet_NaN();
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) throw InputError(where + ": '" + text + "' is not a number");
  return v;
}

mesh::implant::Placement placement_for(const sim::JointSpec& spec, const mesh::implant::Family& family) {
  if (family.name() != "distal_humerus")
    throw InputError("implant family '" + family.name() + "': fitting and optimisation are available for distal_humerus (on the joint's proximal bone) only");
  return sim::proximal_placement(spec);
}

std::string bone_files_key(const sim::BoneSpec& bone) {
  std::string out = bone.name + "\n" + sha256_file(bone.mesh_file) + "\n";
  if (!bone.articular_surface.file.empty()) out += "articular_surface " + sha256_file(bone.articular_surface.file) + "\n";
  return out;
}

const sim::BoneSpec& bone_named(const sim::JointSpec& spec, const std::string& name) {
  for (const auto& b : spec.anatomy.bones)
    if (b.name == name) return b;
  throw InputError("joint: no bone called '" + name + "'");
}

std::vector<Eigen::Vector3d> articular_points(const TriMesh& bone, const mesh::implant::Family& family, const std::vector<double>& start,
                                              const mesh::implant::Placement& placement, double region_m) {
  std::vector<Eigen::Vector3d> out;
  for (Eigen::Index v = 0; v < bone.num_vertices(); ++v) {
    const Eigen::Vector3d p = bone.V.row(v).transpose();
    if (family.articular_distance(start, placement.to_family(p)) <= region_m) out.push_back(p);
  }
  return out;
}

std::string parameters_yaml(const mesh::implant::Family& family, const std::vector<double>& values, const std::string& comment) {
  std::string s = "# " + comment + "\nfamily: " + family.name() + "\nparameters:\n";
  const auto params = family.parameters();
  for (std::size_t i = 0; i < params.size(); ++i)
    s += "  " + params[i].name + ": {value: " + number_text(values[i]) + ", unit: " + params[i].unit + "}\n";
  return s;
}

json parameters_json(const mesh::implant::Family& family, const std::vector<double>& values) {
  json j = json::object();
  const auto params = family.parameters();
  for (std::size_t i = 0; i < params.size(); ++i) j[params[i].name] = values[i];
  return j;
}

json measure_json(const optimize::JointMeasure& m) {
  auto finite_or_null = [](double v) { return std::isfinite(v) ? json(round_to(v, 6)) : json(nullptr); };
  return {{"extension_deg", round_to(m.extension_rad / kDeg, 4)},
          {"flexion_deg", round_to(m.flexion_rad / kDeg, 4)},
          {"valgus_range_deg", round_to(m.valgus_range_rad / kDeg, 4)},
          {"laxity_30_deg", finite_or_null(m.laxity_30_rad / kDeg)},
          {"laxity_90_deg", finite_or_null(m.laxity_90_rad / kDeg)},
          {"peak_contact_force_N", round_to(m.peak_contact_force_N, 3)},
          {"max_penetration_mm", round_to(m.max_penetration_m * 1e3, 4)},
          {"cor_points", m.cor_A.size()}};
}

Study prepare(const StudyConfig& config, Progress& progress) {
  Study s;
  s.config = config;
  s.spec = load_joint_spec(config.joint, config.joint_sets);
  s.spec.model = config.model;
  s.family = &mesh::implant::family(config.objective.family);
  s.placement = placement_for(s.spec, *s.family);
  const sim::BoneSpec& bone = bone_named(s.spec, s.spec.anatomy.roles.proximal);
  Sha256 h;
  h.update(config.text);
  h.update(read_file(config.joint, "joint spec"));
  // A set that replaces a bone's mesh enters by the mesh's bytes (below), not its path: a run
  // folder moved elsewhere keeps its history.
  for (const auto& set : config.joint_sets) {
    const std::string key = set.substr(0, set.find('='));
    h.update("set " + (key.size() > 5 && key.compare(key.size() - 5, 5, ".mesh") == 0 ? key : set) + "\n");
  }
  // Every bone's mesh and the arthro version: a cached evaluation is only valid for the same
  // joint simulated by the same code.
  for (const auto& b : s.spec.anatomy.bones) h.update(bone_files_key(b));
  h.update(std::string("arthro ") + kVersion + "\n");
  s.hash = h.hex();
  if (config.start == "defaults") {
    s.start = mesh::implant::default_values(*s.family);
  } else if (config.start == "fit") {
    auto step = progress.step("fit");
    const TriMesh mesh = mesh::read_mesh(bone.mesh_file, bone.units);
    const std::vector<double> defaults = mesh::implant::default_values(*s.family);
    s.fit = optimize::fit_family(*s.family, articular_points(mesh, *s.family, defaults, s.placement, config.fit_region_mm * 1e-3), s.placement,
                                 defaults);
    s.start = s.fit.values;
    s.fitted = true;
  } else {
    const ImplantParameters p = read_implant_parameters(config.start);
    if (p.family != s.family->name()) throw InputError(config.start, "family", "is " + p.family + ", the study's family is " + s.family->name());
    s.start = p.values;
  }
  {
    auto step = progress.step("native joint");
    s.native = optimize::measure_joint(s.spec, 0.0, progress, config.objective.cor_window_rad);
  }
  return s;
}

void check_out(const std::string& out) {
  if (out.empty()) throw InputError("--out: an output folder is required");
  if (fs::exists(out) && !fs::is_directory(out)) throw InputError("--out " + out + ": exists and is not a folder");
}

void prepare_out(const std::string& out) {
  check_out(out);
  fs::create_directories(out);
  remove_stale_temporaries(out);
}

void finish_report(json& report, const Progress& progress, const fs::path& file, const std::string& json_path) {
  add_steps(report, progress);
  write_json(file.string(), report);
  if (!json_path.empty()) write_json(json_path, report);
}

}  // namespace arthro::pipeline::internal
