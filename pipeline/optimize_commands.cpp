#include "pipeline/optimize_commands.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/parallel.h"
#include "common/plot.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/version.h"
#include "export/write_part.h"
#include "mesh/mesh_io.h"
#include "optimize/fit.h"
#include "pipeline/implant_config.h"
#include "pipeline/joint_config.h"
#include "pipeline/report.h"
#include "pipeline/parameter_table.h"
#include "pipeline/recording_io.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;

// The terms every evaluation reports, in the order history and study files list them.
const std::vector<std::string> kTerms{"cost",          "cor_rms_mm",       "rom_deficit_deg",      "laxity_excess_deg",  "penetration_excess_mm",
                                      "seat_mm",       "extension_deg",    "flexion_deg",          "valgus_range_deg",   "laxity_30_deg",
                                      "laxity_90_deg", "peak_contact_force_N", "max_penetration_mm"};

std::string number(double x) { return number_text(x); }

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

// The family frame on the joint's proximal bone: origin at the joint centre, x lateral (from the
// epicondyles), y proximal (towards the humeral head), z anterior; mirrored for a right arm.
mesh::implant::Placement placement_for(const sim::JointSpec& spec, const mesh::implant::Family& family) {
  if (family.name() != "distal_humerus")
    throw InputError("implant family '" + family.name() + "': fitting and optimisation are available for distal_humerus (on the joint's proximal bone) only");
  const sim::BoneSpec* bone = nullptr;
  for (const auto& b : spec.bones)
    if (b.name == spec.roles.proximal) bone = &b;
  if (!bone) throw InputError("joint: no proximal bone '" + spec.roles.proximal + "'");
  for (const char* l : {"medial_epicondyle", "lateral_epicondyle", "head_centre"})
    if (!bone->landmarks_B.count(l))
      throw InputError("bones." + bone->name + ".landmarks_mm: placing the implant needs '" + std::string(l) + "'");
  if (!spec.roles.centre_P.allFinite()) throw InputError("joint.centre_mm: placing the implant needs the joint centre on the flexion axis");
  const Eigen::Vector3d c = spec.roles.centre_P;
  const Eigen::Vector3d lateral = bone->landmarks_B.at("lateral_epicondyle") - bone->landmarks_B.at("medial_epicondyle");
  const Eigen::Vector3d proximal = bone->landmarks_B.at("head_centre") - c;
  const bool right = spec.roles.side == sim::analysis::Side::right;
  const Eigen::Vector3d anterior = right ? proximal.cross(lateral) : lateral.cross(proximal);
  return mesh::implant::placement_from_axes(c, lateral, proximal, anterior);
}

const sim::BoneSpec& bone_named(const sim::JointSpec& spec, const std::string& name) {
  for (const auto& b : spec.bones)
    if (b.name == name) return b;
  throw InputError("joint: no bone called '" + name + "'");
}

// Bone vertices within `region_m` of the start surface and inside its axial extent.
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
    s += "  " + params[i].name + ": {value: " + number(values[i]) + ", unit: " + params[i].unit + "}\n";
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

// What `optimize` and `sensitivity` both start from.
struct Study {
  StudyConfig config;
  sim::JointSpec spec;
  const mesh::implant::Family* family = nullptr;
  mesh::implant::Placement placement;
  std::vector<double> start;
  optimize::FitResult fit;
  bool fitted = false;
  optimize::JointMeasure native;
  std::string hash;  ///< config, joint spec and proximal-bone mesh bytes
};

Study prepare(const StudyConfig& config, Progress& progress) {
  Study s;
  s.config = config;
  s.spec = load_joint_spec(config.joint, config.joint_sets);
  s.family = &mesh::implant::family(config.objective.family);
  s.placement = placement_for(s.spec, *s.family);
  const sim::BoneSpec& bone = bone_named(s.spec, s.spec.roles.proximal);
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
  for (const auto& b : s.spec.bones) h.update(b.name + "\n" + sha256_file(b.mesh_file) + "\n");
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

// History file: one row per evaluation, parameters and terms in their shortest exact form.
std::string history_header(const optimize::ImplantObjective& objective) {
  std::string h = "evaluation,phase,status";
  const auto params = objective.family().parameters();
  for (int i : objective.free()) h += "," + params[static_cast<std::size_t>(i)].name;
  for (const std::string& t : kTerms) h += "," + t;
  return h + ",error\n";
}

std::string history_row(int index, const optimize::Evaluation& e) {
  std::string r = std::to_string(index) + "," + e.phase + "," + (e.ok ? "ok" : "failed");
  for (double x : e.x) r += "," + number(x);
  for (const std::string& t : kTerms) {
    const auto it = e.terms.find(t);
    const double v = t == "cost" ? e.cost : it == e.terms.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    r += "," + (std::isfinite(v) ? number(v) : std::string("nan"));
  }
  std::string error = e.error;
  std::replace(error.begin(), error.end(), ',', ';');
  std::replace(error.begin(), error.end(), '\n', ' ');
  return r + "," + error + "\n";
}

// Loads a history written for the same study into the cache (the replay of a resumed run).
int load_history(const fs::path& file, const std::string& hash, const optimize::ImplantObjective& objective, optimize::EvaluationCache& cache) {
  if (!fs::exists(file)) return 0;
  std::ifstream in(file);
  std::string first;
  std::getline(in, first);
  if (first != "# study " + hash)
    throw InputError(file.string(), "line 1", "this folder holds another study's history (config, joint or bone changed): use a new --out folder or remove it");
  std::string rest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const CsvTable t = parse_csv(rest, file.string());
  const std::size_t k = objective.free().size();
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    if (row.size() < 3 + k + kTerms.size()) continue;
    optimize::Evaluation e;
    e.ok = row[2] == "ok";
    const std::string where = file.string() + ":line " + std::to_string(t.lines[r] + 1);
    for (std::size_t j = 0; j < k; ++j) e.x.push_back(parse_exact(row[3 + j], where));
    for (std::size_t j = 0; j < kTerms.size(); ++j) e.terms[kTerms[j]] = parse_exact(row[3 + k + j], where);
    e.cost = e.terms.at("cost");
    e.error = row.back();
    cache.insert(e);
  }
  return static_cast<int>(cache.size());
}

// The native joint's curves solid and the implanted joint's dashed. `curves` gives one joint's
// series; a single unnamed series takes the joint's name, named ones get "(implanted)" appended.
Plot comparison_plot(Plot plot, const optimize::JointMeasure& native, const optimize::JointMeasure& implanted, const std::string& implanted_name,
                     const std::function<std::vector<Series>(const optimize::JointMeasure&)>& curves) {
  for (const auto* m : {&native, &implanted}) {
    const bool is_native = m == &native;
    std::vector<Series> list = curves(*m);
    for (std::size_t k = 0; k < list.size(); ++k) {
      Series& s = list[k];
      if (s.name.empty()) s.name = is_native ? "native" : implanted_name;
      else if (!is_native) s.name += " (implanted)";
      s.dashed = !is_native;
      if (list.size() > 1) s.colour = static_cast<int>(k);
      plot.series.push_back(std::move(s));
    }
  }
  return plot;
}

std::string write_plot(const fs::path& out, const Plot& plot) {
  write_file_atomic(out, plot_svg(plot));
  return out.filename().string();
}

std::string write_cor_plot(const fs::path& out, const optimize::JointMeasure& native, const optimize::JointMeasure& implanted, const std::string& label) {
  Plot plot{"cor_paths", "COR path (helical axis), sagittal plane of the humerus frame", "anterior [mm]", "proximal [mm]", false, false, {}};
  return write_plot(out, comparison_plot(plot, native, implanted, label, [](const optimize::JointMeasure& m) {
                      Series s;
                      for (const auto& p : m.cor_A) {
                        s.x.push_back(p.x() * 1e3);
                        s.y.push_back(p.y() * 1e3);
                      }
                      return std::vector<Series>{s};
                    }));
}

std::string write_valgus_plot(const fs::path& out, const optimize::JointMeasure& native, const optimize::JointMeasure& implanted) {
  Plot plot{"valgus_varus", "Valgus-varus angle over passive flexion", "flexion [deg]", "valgus (+) [deg]", false, false, {}};
  return write_plot(out, comparison_plot(plot, native, implanted, "implanted (optimum)", [](const optimize::JointMeasure& m) {
                      Series s;
                      for (std::size_t i = 0; i < m.valgus_rad.size(); ++i) {
                        s.x.push_back(m.valgus_flexion_rad[i] / kDeg);
                        s.y.push_back(m.valgus_rad[i] / kDeg);
                      }
                      return std::vector<Series>{s};
                    }));
}

std::string write_moment_arm_plot(const fs::path& out, const optimize::JointMeasure& native, const optimize::JointMeasure& implanted) {
  Plot plot{"moment_arms", "Muscle moment arms (tendon excursion): native solid, implanted dashed", "flexion [deg]", "moment arm [mm]", false, false, {}};
  return write_plot(out, comparison_plot(plot, native, implanted, "", [](const optimize::JointMeasure& m) {
                      std::vector<Series> list;
                      for (const auto& c : m.moment_arms) {
                        Series s;
                        s.name = c.muscle;
                        for (std::size_t i = 0; i < c.flexion_rad.size(); ++i) {
                          s.x.push_back(c.flexion_rad[i] / kDeg);
                          s.y.push_back(c.moment_arm_m[i] * 1e3);
                        }
                        list.push_back(std::move(s));
                      }
                      return list;
                    }));
}

struct OptimizationRun {
  optimize::OptimizerResult result;
  std::vector<optimize::Evaluation> history;
};

OptimizationRun optimise(const optimize::ImplantObjective& objective, const optimize::OptimizerSettings& settings, const fs::path& history_file,
                         const std::string& hash, const std::vector<double>& x0, Progress& progress,
                         Verbosity verbosity) {
  optimize::EvaluationCache cache;
  const int cached = load_history(history_file, hash, objective, cache);
  if (cached > 0) say(verbosity, "resuming: " + std::to_string(cached) + " evaluations in " + history_file.string());
  OptimizationRun run;
  std::string text = "# study " + hash + "\n" + history_header(objective);
  auto step = progress.step("optimise");
  const auto box = objective.bounds();
  run.result = optimize::minimize(
      [&](const std::vector<double>& x) { return objective(x); }, x0, box.lower, box.upper, settings, cache,
      [&](const optimize::Evaluation& e) {
        run.history.push_back(e);
        text += history_row(static_cast<int>(run.history.size()), e);
        write_file_atomic(history_file, text);
        if (!e.ok) progress.warn("evaluation " + std::to_string(run.history.size()) + " failed (penalised): " + e.error);
      });
  return run;
}

std::string write_convergence_plot(const fs::path& out, const std::vector<optimize::Evaluation>& history) {
  Plot plot;
  plot.name = "convergence";
  plot.title = "Optimisation: cost per evaluation";
  plot.x_label = "evaluation";
  plot.y_label = "cost";
  plot.log_y = true;
  Series each{"evaluation", {}, {}, false, -1}, best{"best so far", {}, {}, false, -1};
  double b = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < history.size(); ++i) {
    b = std::min(b, history[i].cost);
    each.x.push_back(static_cast<double>(i + 1));
    each.y.push_back(std::max(history[i].cost, 1e-6));
    best.x.push_back(static_cast<double>(i + 1));
    best.y.push_back(std::max(b, 1e-6));
  }
  plot.series = {each, best};
  write_file_atomic(out, plot_svg(plot));
  return out.filename().string();
}

// Inputs are read and checked before the output folder is made: bad input leaves nothing.
void check_out(const std::string& out) {
  if (out.empty()) throw InputError("--out: an output folder is required");
  if (fs::exists(out) && !fs::is_directory(out)) throw InputError("--out " + out + ": exists and is not a folder");
}

void prepare_out(const std::string& out) {
  check_out(out);
  fs::create_directories(out);
  remove_stale_temporaries(out);
}

}  // namespace

int run_implant_fit(const ImplantFitOptions& o, Verbosity verbosity) {
  check_output(o.out, o.joint);
  if (!(o.region_mm >= 0.5 && o.region_mm <= 20)) throw InputError("--region-mm must be in [0.5, 20], got " + number(o.region_mm));
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const sim::JointSpec spec = load_joint_spec(o.joint);
  const auto& family = mesh::implant::family(o.family);
  const mesh::implant::Placement placement = placement_for(spec, family);
  const sim::BoneSpec& bone = bone_named(spec, spec.roles.proximal);
  const TriMesh mesh = mesh::read_mesh(bone.mesh_file, bone.units);
  const std::vector<double> defaults = mesh::implant::default_values(family);
  optimize::FitResult fit;
  {
    auto step = progress.step("fit");
    fit = optimize::fit_family(family, articular_points(mesh, family, defaults, placement, o.region_mm * 1e-3), placement, defaults);
  }
  write_file_atomic(o.out, parameters_yaml(family, fit.values,
                                           "fitted to " + bone.name + " of " + o.joint + " (arthro implant fit): RMS " + number(round_to(fit.rms_m * 1e3, 4)) + " mm"));
  json report = {{"command", "implant fit"},           {"arthro_version", kVersion},
                 {"family", family.name()},            {"bone", bone.name},
                 {"parameters", parameters_json(family, fit.values)},
                 {"rms_mm", round_to(fit.rms_m * 1e3, 4)}, {"max_mm", round_to(fit.max_m * 1e3, 4)},
                 {"points_used", fit.points_used},     {"points_given", fit.points_given},
                 {"evaluations", fit.evaluations}};
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  say(verbosity, "fit RMS " + number(round_to(fit.rms_m * 1e3, 3)) + " mm over " + std::to_string(fit.points_used) + " points");
  return 0;
}

int run_optimize(const OptimizeOptions& o, Verbosity verbosity) { return run_optimize_study(read_study_config(o.config), o, verbosity); }

int run_optimize_study(StudyConfig config, const OptimizeOptions& o, Verbosity verbosity) {
  config.objective.measure_laxity = false;
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const Study study = prepare(config, progress);
  prepare_out(o.out);
  const optimize::ImplantObjective objective(study.spec, study.placement, config.objective, optimize::Targets{study.native}, study.start);
  const fs::path out(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  const OptimizationRun run = optimise(objective, config.optimizer, out / "history.csv", study.hash, objective.start(), progress, verbosity);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const std::vector<double> best = objective.values(run.result.x);
  const auto best_eval = std::min_element(run.history.begin(), run.history.end(), [](const auto& a, const auto& b) { return a.cost < b.cost; });
  if (best_eval == run.history.end() || !best_eval->ok)
    throw ProcessError("optimize: no evaluation succeeded (" + std::to_string(run.result.failed) + " failed; see " + (out / "history.csv").string() + ")");

  // The implant at the optimum, at the final resolution, and the implanted bone.
  json outputs = json::object();
  optimize::JointMeasure implanted;
  {
    auto step = progress.step("final implant");
    optimize::ObjectiveSettings final_settings = config.objective;
    final_settings.edge_m = config.final_edge_mm * 1e-3;
    const optimize::ImplantObjective final_objective(study.spec, study.placement, final_settings, optimize::Targets{study.native}, best);
    mesh::implant::Installation inst;
    const sim::JointSpec spec = final_objective.implanted_spec(best, &inst);
    exporter::PartWriteOptions wo;
    wo.parameter_hash = mesh::implant::parameter_hash(*study.family, best);
    wo.name = study.family->name();
    const TriMesh implant = study.family->make(best, {config.final_edge_mm * 1e-3});
    exporter::write_part(out / "implant.stl", mesh::implant::place(implant, mesh::implant::Placement{}), wo);
    exporter::write_part(out / "implant_on_bone.stl", mesh::implant::place(implant, study.placement), wo);
    exporter::write_part(out / "implanted_bone.stl", inst.bone, wo);
    Progress quiet;
    optimize::JointRecording recording;
    // The laxity protocol: its unloaded run is the passive sweep, and the loaded ones give the
    // implanted joint's laxity for the comparison.
    implanted = optimize::measure_joint(spec, config.objective.laxity_load_N, quiet, config.objective.cor_window_rad, &recording);
    fs::create_directories(out / "implanted_recording");
    write_recording(out / "implanted_recording", recording.meta, recording.runs, {{"command", "optimize"}, {"arthro_version", kVersion}});
    outputs["implant"] = "implant.stl";
    outputs["implanted_recording"] = "implanted_recording";
    outputs["implant_on_bone"] = "implant_on_bone.stl";
    outputs["implanted_bone"] = "implanted_bone.stl";
  }
  write_file_atomic(out / "best.yaml", parameters_yaml(*study.family, best, "optimum of " + o.config + " (arthro optimize), cost " + number(run.result.cost)));
  outputs["parameters"] = "best.yaml";
  outputs["history"] = "history.csv";
  outputs["convergence_plot"] = write_convergence_plot(out / "convergence.svg", run.history);
  outputs["cor_plot"] = write_cor_plot(out / "cor_paths.svg", study.native, implanted, "implanted (optimum)");
  outputs["valgus_plot"] = write_valgus_plot(out / "valgus_varus.svg", study.native, implanted);
  outputs["moment_arm_plot"] = write_moment_arm_plot(out / "moment_arms.svg", study.native, implanted);

  json terms = json::object();
  for (const auto& [k, v] : best_eval->terms) terms[k] = std::isfinite(v) ? json(round_to(v, 6)) : json(nullptr);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const int fresh = run.result.evaluations - run.result.cached;
  std::vector<double> times;
  for (const auto& e : run.history)
    if (!e.cached) times.push_back(e.time_s);
  std::sort(times.begin(), times.end());
  const json median_time = times.empty() ? json(nullptr) : json(round_to(times[times.size() / 2], 3));
  json report = {{"command", "optimize"},
                 {"arthro_version", kVersion},
                 {"study_hash", study.hash},
                 {"family", study.family->name()},
                 {"algorithm", config.optimizer.algorithm},
                 {"polish", config.optimizer.polish},
                 {"start", parameters_json(*study.family, study.start)},
                 {"best", parameters_json(*study.family, best)},
                 {"best_terms", terms},
                 {"cost", round_to(run.result.cost, 6)},
                 {"evaluations", run.result.evaluations},
                 {"cached_evaluations", run.result.cached},
                 {"failed_evaluations", run.result.failed},
                 {"stop_reason", run.result.stop_reason},
                 {"optimise_time_s", round_to(seconds, 3)},
                 {"median_evaluation_time_s", median_time},
                 {"evaluations_per_minute_per_core", fresh > 0 ? json(round_to(fresh / (seconds / 60.0) / cores, 3)) : json(nullptr)},
                 {"native", measure_json(study.native)},
                 {"implanted_final", measure_json(implanted)},
                 {"outputs", outputs}};
  if (study.fitted) report["fit"] = {{"rms_mm", round_to(study.fit.rms_m * 1e3, 4)}, {"points_used", study.fit.points_used}};
  add_steps(report, progress);
  write_json((out / "optimize.json").string(), report);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  say(verbosity, "optimum cost " + number(round_to(run.result.cost, 4)) + " after " + std::to_string(run.result.evaluations) + " evaluations (" +
                run.result.stop_reason + ")");
  return 0;
}

int run_optimize_recover(const RecoverOptions& o, Verbosity verbosity) {
  StudyConfig config;
  if (!o.config.empty()) config = read_study_config(o.config);
  config.joint = o.joint;
  config.objective.measure_laxity = false;
  if (o.max_evaluations > 0) config.optimizer.max_evaluations = o.max_evaluations;
  if (!o.free.empty()) config.objective.free = o.free;
  const ImplantParameters truth = read_implant_parameters(o.truth);
  config.objective.family = truth.family;
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const sim::JointSpec spec = load_joint_spec(config.joint);
  const auto& family = mesh::implant::family(truth.family);
  const mesh::implant::Placement placement = placement_for(spec, family);
  prepare_out(o.out);
  optimize::JointMeasure native, patient;
  {
    auto step = progress.step("synthetic patient");
    native = optimize::measure_joint(spec, 0.0, progress, config.objective.cor_window_rad);
    const optimize::ImplantObjective build(spec, placement, config.objective, optimize::Targets{native}, truth.values);
    patient = build.measure(truth.values);
    patient.slack_length_m = native.slack_length_m;
  }
  const std::vector<double> defaults = mesh::implant::default_values(family);
  const optimize::ImplantObjective objective(spec, placement, config.objective, optimize::Targets{patient}, defaults);
  Sha256 h;
  h.update("recover\n" + read_file(o.truth, "truth") + config.text + read_file(config.joint, "joint spec"));
  for (const auto& b : spec.bones) h.update(b.name + "\n" + sha256_file(b.mesh_file) + "\n");
  h.update(std::string("arthro ") + kVersion + "\n");
  for (const auto& n : config.objective.free) h.update(n + "\n");
  h.update(std::to_string(config.optimizer.max_evaluations));
  const fs::path out(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  const OptimizationRun run = optimise(objective, config.optimizer, out / "history.csv", h.hex(), objective.start(), progress, verbosity);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<double> recovered = objective.values(run.result.x);
  const auto best_eval = std::min_element(run.history.begin(), run.history.end(), [](const auto& a, const auto& b) { return a.cost < b.cost; });

  // The objective's noise floor: the COR RMS of the truth itself, moved by a millionth of each
  // free parameter's range. The simulated motion is chaotic (contact): what the optimiser can
  // resolve is bounded by this.
  json noise = json::array();
  {
    auto step = progress.step("noise floor");
    const auto box = objective.bounds();
    const std::vector<double>& lo = box.lower;
    const std::vector<double>& hi = box.upper;
    for (double sign : {1.0, -1.0}) {
      std::vector<double> x;
      for (std::size_t j = 0; j < objective.free().size(); ++j)
        x.push_back(std::clamp(truth.values[static_cast<std::size_t>(objective.free()[j])] + sign * 1e-6 * (hi[j] - lo[j]), lo[j], hi[j]));
      try {
        noise.push_back(round_to(objective(x).terms.at("cor_rms_mm"), 6));
      } catch (const std::exception& e) {
        noise.push_back(nullptr);
        progress.warn(std::string("noise-floor evaluation failed: ") + e.what());
      }
    }
  }
  json per = json::array();
  const auto params = family.parameters();
  for (int i : objective.free()) {
    const auto u = static_cast<std::size_t>(i);
    per.push_back({{"name", params[u].name},
                   {"unit", params[u].unit},
                   {"truth", truth.values[u]},
                   {"start", defaults[u]},
                   {"recovered", round_to(recovered[u], 6)},
                   {"error", round_to(recovered[u] - truth.values[u], 6)}});
  }
  write_file_atomic(out / "recovered.yaml", parameters_yaml(family, recovered, "recovered by arthro optimize recover from the defaults"));
  json report = {{"command", "optimize recover"},
                 {"arthro_version", kVersion},
                 {"family", family.name()},
                 {"joint", config.joint.string()},
                 {"algorithm", config.optimizer.algorithm},
                 {"parameters", per},
                 {"cor_rms_mm", best_eval != run.history.end() && best_eval->terms.count("cor_rms_mm") ? json(round_to(best_eval->terms.at("cor_rms_mm"), 6)) : json(nullptr)},
                 {"cost", round_to(run.result.cost, 6)},
                 {"evaluations", run.result.evaluations},
                 {"cached_evaluations", run.result.cached},
                 {"failed_evaluations", run.result.failed},
                 {"stop_reason", run.result.stop_reason},
                 {"time_s", round_to(seconds, 3)},
                 {"noise_floor_cor_rms_mm", noise},
                 {"patient", measure_json(patient)},
                 {"native", measure_json(native)}};
  add_steps(report, progress);
  write_file_atomic(out / "recover.json", report.dump(2) + "\n");
  if (!o.json_path.empty()) write_json(o.json_path, report);
  return 0;
}

namespace {

// The outputs a sensitivity study reports for each point.
std::vector<std::string> sensitivity_outputs(bool laxity) {
  std::vector<std::string> out{"cor_rms_mm", "rom_deg", "valgus_range_deg", "peak_contact_force_N"};
  if (laxity) {
    out.push_back("laxity_30_deg");
    out.push_back("laxity_90_deg");
  }
  return out;
}

std::vector<double> output_values(const optimize::Evaluation& e, const std::vector<std::string>& names) {
  std::vector<double> y;
  for (const std::string& n : names) {
    if (!e.ok) {
      y.push_back(std::numeric_limits<double>::quiet_NaN());
    } else if (n == "rom_deg") {
      y.push_back(e.terms.at("flexion_deg") - e.terms.at("extension_deg"));
    } else {
      y.push_back(e.terms.at(n));
    }
  }
  return y;
}

struct SensitivitySetup {
  Study study;
  std::unique_ptr<optimize::ImplantObjective> objective;
  optimize::Design design;
  std::vector<std::string> outputs;
};

SensitivitySetup sensitivity_setup(const StudyConfig& config, Progress& progress) {
  SensitivitySetup s;
  s.study = prepare(config, progress);
  const auto& family = *s.study.family;
  std::vector<double> nominal = s.study.start;
  if (!config.nominal.empty()) {
    const ImplantParameters p = read_implant_parameters(config.nominal);
    if (p.family != family.name()) throw InputError(config.nominal, "family", "is " + p.family + ", the study's family is " + family.name());
    nominal = p.values;
  }
  optimize::ObjectiveSettings os = config.objective;
  os.free = config.factors.empty() ? config.objective.free : config.factors;
  s.objective = std::make_unique<optimize::ImplantObjective>(s.study.spec, s.study.placement, os, optimize::Targets{s.study.native}, nominal);
  const auto params = family.parameters();
  std::vector<optimize::Factor> factors;
  const auto box = s.objective->bounds();
  for (std::size_t j = 0; j < s.objective->free().size(); ++j) {
    const auto u = static_cast<std::size_t>(s.objective->free()[j]);
    factors.push_back({params[u].name, box.lower[j], box.upper[j], nominal[u]});
  }
  s.design = optimize::make_design(factors, config.sensitivity);
  s.outputs = sensitivity_outputs(os.measure_laxity || os.weights.laxity_per_deg > 0);
  // The study hash covers the design and everything the points are evaluated on.
  s.design.hash = sha256_hex(s.design.hash + s.study.hash);
  return s;
}

std::string point_row(std::size_t index, const std::vector<double>& x, const std::vector<double>& y, const std::string& status) {
  std::string r = std::to_string(index) + "," + status;
  for (double v : x) r += "," + number(v);
  for (double v : y) r += "," + (std::isfinite(v) ? number(v) : std::string("nan"));
  return r + "\n";
}

std::string points_header(const optimize::Design& d, const std::vector<std::string>& outputs) {
  std::string h = "# study " + d.hash + "\npoint,status";
  for (const auto& f : d.factors) h += "," + f.name;
  for (const auto& o : outputs) h += "," + o;
  return h + "\n";
}

// Reads a shard file's rows into `y` (by point index); returns how many rows it held.
int read_points(const fs::path& file, const optimize::Design& d, const std::vector<std::string>& outputs, std::vector<std::vector<double>>& y,
                std::vector<char>& have) {
  const std::string text = read_file(file, "sensitivity shard");
  const auto nl = text.find('\n');
  if (text.substr(0, nl) != "# study " + d.hash)
    throw InputError(file.string(), "line 1", "belongs to another study (config, joint, bone or design differ)");
  const CsvTable t = parse_csv(text.substr(nl + 1), file.string());
  const std::size_t k = d.factors.size();
  int rows = 0;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const std::string where = file.string() + ":line " + std::to_string(t.lines[r] + 1);
    if (row.size() != 2 + k + outputs.size()) throw InputError(where + ": expected " + std::to_string(2 + k + outputs.size()) + " fields");
    const double index = parse_exact(row[0], where);
    if (!(index >= 0 && index < static_cast<double>(d.points.size())) || index != std::floor(index)) throw InputError(where + ": no point " + row[0]);
    const auto i = static_cast<std::size_t>(index);
    std::vector<double> v;
    for (std::size_t j = 0; j < outputs.size(); ++j) v.push_back(parse_exact(row[2 + k + j], where));
    y[i] = v;
    have[i] = 1;
    ++rows;
  }
  return rows;
}

json analyse_and_write(const fs::path& out, const optimize::Design& d, const std::vector<std::string>& outputs,
                       const std::vector<std::vector<double>>& y) {
  optimize::Evaluations ev{outputs, y};
  const optimize::SensitivityResult r = optimize::analyse(d, ev);
  std::string csv = "output,factor";
  const bool local = r.method == optimize::SensitivityMethod::local, morris = r.method == optimize::SensitivityMethod::morris;
  csv += local ? ",derivative,elasticity,range_effect\n" : morris ? ",mu,mu_star,sigma,effects\n" : ",first,first_low,first_high,total,total_low,total_high\n";
  json effects = json::array();
  auto num = [](double v) { return std::isfinite(v) ? number(v) : std::string("nan"); };
  auto j = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (const auto& e : r.effects) {
    csv += e.output + "," + e.factor;
    json je = {{"output", e.output}, {"factor", e.factor}};
    if (local) {
      csv += "," + num(e.derivative) + "," + num(e.elasticity) + "," + num(e.range_effect);
      je.update({{"derivative", j(e.derivative)}, {"elasticity", j(e.elasticity)}, {"range_effect", j(e.range_effect)}});
    } else if (morris) {
      csv += "," + num(e.mu) + "," + num(e.mu_star) + "," + num(e.sigma) + "," + std::to_string(e.effects);
      je.update({{"mu", j(e.mu)}, {"mu_star", j(e.mu_star)}, {"sigma", j(e.sigma)}, {"effects", e.effects}});
    } else {
      csv += "," + num(e.first) + "," + num(e.first_low) + "," + num(e.first_high) + "," + num(e.total) + "," + num(e.total_low) + "," + num(e.total_high);
      je.update({{"first", j(e.first)}, {"first_ci", {j(e.first_low), j(e.first_high)}}, {"total", j(e.total)}, {"total_ci", {j(e.total_low), j(e.total_high)}}});
    }
    csv += "\n";
    effects.push_back(je);
  }
  write_file_atomic(out / "sensitivity.csv", csv);
  json plots = json::array();
  // One chart per output: tornado (local), mu*-sigma (Morris), index bars with intervals (Sobol).
  const std::size_t k = d.factors.size();
  for (std::size_t o = 0; o < outputs.size(); ++o) {
    const std::string file = "sensitivity_" + outputs[o] + ".svg";
    if (morris) {
      Plot plot;
      plot.name = file;
      plot.title = "Morris screening: " + outputs[o];
      plot.x_label = "mu* (per full parameter range)";
      plot.y_label = "sigma";
      for (std::size_t i = 0; i < k; ++i) {
        const auto& e = r.effects[o * k + i];
        plot.series.push_back({e.factor, {e.mu_star}, {e.sigma}, false, -1});
      }
      write_file_atomic(out / file, plot_svg(plot));
    } else {
      BarChart chart;
      chart.title = (local ? "Local sensitivity (tornado): " : "Sobol indices: ") + outputs[o];
      chart.value_label = local ? outputs[o] + " change over each parameter's full range" : "index (95 % bootstrap interval)";
      std::vector<std::size_t> order(k);
      for (std::size_t i = 0; i < k; ++i) order[i] = i;
      if (local)  // tornado: largest effect on top
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
          const double ea = std::abs(r.effects[o * k + a].range_effect), eb = std::abs(r.effects[o * k + b].range_effect);
          return (std::isfinite(ea) ? ea : -1) > (std::isfinite(eb) ? eb : -1);
        });
      chart.groups = local ? std::vector<std::string>{"range effect"} : std::vector<std::string>{"first order", "total"};
      chart.values.resize(chart.groups.size());
      if (!local) chart.low.resize(2), chart.high.resize(2);
      for (std::size_t i : order) {
        const auto& e = r.effects[o * k + i];
        chart.categories.push_back(e.factor);
        if (local) {
          chart.values[0].push_back(e.range_effect);
        } else {
          chart.values[0].push_back(e.first);
          chart.values[1].push_back(e.total);
          chart.low[0].push_back(e.first_low);
          chart.high[0].push_back(e.first_high);
          chart.low[1].push_back(e.total_low);
          chart.high[1].push_back(e.total_high);
        }
      }
      write_file_atomic(out / file, bar_chart_svg(chart));
    }
    plots.push_back(file);
  }
  json report = {{"method", optimize::method_name(r.method)}, {"points", d.points.size()}, {"failed_points", r.failed_points},
                 {"samples_used", r.samples_used},              {"effects", effects}, {"plots", plots}};
  if (local) report["nominal_output"] = r.nominal_output;
  return report;
}

}  // namespace

namespace {

// Evaluates this shard's points of `s.design` in parallel. Each point's row is its own file in
// OUT/points, written atomically as it finishes, and reused when present: a killed study
// resumes from them. Writes OUT/shard_I_of_N.csv and returns the shard's report entries.
json evaluate_shard(const SensitivitySetup& s, const fs::path& out, const std::string& shard_text, int jobs, const std::string& what, Progress& progress,
                    Verbosity verbosity) {
  const optimize::Shard shard = optimize::parse_shard(shard_text);
  const std::vector<std::size_t> mine = optimize::shard_points(s.design.points.size(), shard);
  const fs::path points_dir = out / "points";
  fs::create_directories(points_dir);
  remove_stale_temporaries(points_dir);
  const std::string header = points_header(s.design, s.outputs);
  std::vector<std::string> rows(mine.size());
  std::vector<char> done(mine.size(), 0);
  int reused = 0;
  for (std::size_t m = 0; m < mine.size(); ++m) {
    const fs::path f = points_dir / (std::to_string(mine[m]) + ".csv");
    if (!fs::exists(f)) continue;
    const std::string text = read_file(f, what + " point");
    if (text.rfind(header, 0) != 0) continue;
    rows[m] = text.substr(header.size());
    done[m] = 1;
    ++reused;
  }
  if (reused) say(verbosity, "resuming: " + std::to_string(reused) + " of " + std::to_string(mine.size()) + " points already evaluated");
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex m_progress;
  int failed = 0;
  {
    auto step = progress.step("evaluate " + std::to_string(mine.size()) + " points");
    parallel_tasks(
        mine.size(),
        [&](std::size_t m) {
          if (done[m]) return;
          const std::size_t i = mine[m];
          const std::vector<double>& x = s.design.points[i];
          optimize::Evaluation e;
          try {
            e = (*s.objective)(x);
          } catch (const std::exception& ex) {
            e.ok = false;
            e.error = ex.what();
          }
          rows[m] = point_row(i, x, output_values(e, s.outputs), e.ok ? "ok" : "failed");
          write_file_atomic(points_dir / (std::to_string(i) + ".csv"), header + rows[m]);
          if (!e.ok) {
            std::lock_guard<std::mutex> lock(m_progress);
            ++failed;
            progress.warn("point " + std::to_string(i) + " failed: " + e.error);
          }
        },
        static_cast<unsigned>(jobs));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::string text = header;
  for (const auto& r : rows) text += r;
  const std::string shard_name = "shard_" + std::to_string(shard.index) + "_of_" + std::to_string(shard.count) + ".csv";
  write_file_atomic(out / shard_name, text);
  return {{"arthro_version", kVersion},   {"study_hash", s.design.hash},   {"shard", shard_text},
          {"points_in_shard", mine.size()}, {"points_reused", reused},      {"points_failed", failed},
          {"evaluate_time_s", round_to(seconds, 3)}, {"shard_file", shard_name}};
}

// Every point's outputs from the shard files in `dirs`; InputError when one is missing.
std::vector<std::vector<double>> merge_shards(const SensitivitySetup& s, const std::vector<std::string>& dirs, const std::string& command, int* files_read) {
  std::vector<std::vector<double>> y(s.design.points.size());
  std::vector<char> have(s.design.points.size(), 0);
  int files = 0;
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw InputError(command + ": '" + dir + "' is not a folder");
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("shard_", 0) == 0 && entry.path().extension() == ".csv") {
        read_points(entry.path(), s.design, s.outputs, y, have);
        ++files;
      }
    }
  }
  const auto missing = std::count(have.begin(), have.end(), 0);
  if (missing > 0)
    throw InputError(command + ": " + std::to_string(missing) + " of " + std::to_string(have.size()) + " points are in none of the " +
                     std::to_string(files) + " shard files (run the missing shards first)");
  if (files_read) *files_read = files;
  return y;
}

// A sweep: the study's objective at each row of a parameter table (its columns are the free
// parameters; the others keep the study's start values).
struct SweepSetup {
  SensitivitySetup points;
  std::vector<std::string> names;  ///< row names, in table order
};

SweepSetup sweep_setup(const StudyConfig& config, const std::string& table, Progress& progress) {
  SweepSetup w;
  SensitivitySetup& s = w.points;
  s.study = prepare(config, progress);
  const auto& family = *s.study.family;
  const ParameterTable t = read_parameter_table(table, family, s.study.start);
  optimize::ObjectiveSettings os = config.objective;
  os.free = t.columns;
  s.objective = std::make_unique<optimize::ImplantObjective>(s.study.spec, s.study.placement, os, optimize::Targets{s.study.native}, s.study.start);
  const auto params = family.parameters();
  for (const int i : s.objective->free()) {
    const auto& p = params[static_cast<std::size_t>(i)];
    s.design.factors.push_back({p.name, p.lower, p.upper, s.study.start[static_cast<std::size_t>(i)]});
  }
  for (const ParameterRow& row : t.rows) {
    std::vector<double> x;
    for (const int i : s.objective->free()) x.push_back(row.values[static_cast<std::size_t>(i)]);
    s.design.points.push_back(x);
    w.names.push_back(row.name);
  }
  s.outputs = kTerms;
  s.design.hash = sha256_hex("sweep\n" + read_file(table, "parameter table") + s.study.hash);
  return w;
}

// sweep.csv: one row per table row, in table order: name, status, the free parameters, every term.
void write_sweep_csv(const fs::path& file, const SweepSetup& w, const std::vector<std::vector<double>>& y) {
  const SensitivitySetup& s = w.points;
  std::string csv = "name,status";
  for (const auto& f : s.design.factors) csv += "," + f.name;
  for (const auto& o : s.outputs) csv += "," + o;
  csv += "\n";
  for (std::size_t i = 0; i < s.design.points.size(); ++i) {
    const bool ok = std::any_of(y[i].begin(), y[i].end(), [](double v) { return std::isfinite(v); });
    std::vector<double> x = s.design.points[i];
    csv += point_row(i, x, y[i], ok ? "ok" : "failed").replace(0, std::to_string(i).size(), w.names[i]);
  }
  write_file_atomic(file, csv);
}

std::vector<std::vector<double>> shard_outputs(const SensitivitySetup& s, const fs::path& shard_file) {
  std::vector<std::vector<double>> y(s.design.points.size());
  std::vector<char> have(s.design.points.size(), 0);
  read_points(shard_file, s.design, s.outputs, y, have);
  return y;
}

}  // namespace

int run_sensitivity(const SensitivityOptions& o, Verbosity verbosity) { return run_sensitivity_study(read_study_config(o.config), o, verbosity); }

int run_sensitivity_study(const StudyConfig& config, const SensitivityOptions& o, Verbosity verbosity) {
  optimize::parse_shard(o.shard);
  if (o.jobs < 0) throw InputError("--jobs must be >= 0 (0: all cores), got " + std::to_string(o.jobs));
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SensitivitySetup s = sensitivity_setup(config, progress);
  prepare_out(o.out);
  const fs::path out(o.out);
  json report = evaluate_shard(s, out, o.shard, o.jobs, "sensitivity", progress, verbosity);
  report["command"] = "sensitivity";
  if (optimize::parse_shard(o.shard).count == 1) report["analysis"] = analyse_and_write(out, s.design, s.outputs, shard_outputs(s, out / report["shard_file"].get<std::string>()));
  add_steps(report, progress);
  write_json((out / "sensitivity.json").string(), report);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  return 0;
}

int run_sensitivity_merge(const SensitivityMergeOptions& o, Verbosity verbosity) {
  if (o.shards.empty()) throw InputError("sensitivity merge: give the shard folders to merge");
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SensitivitySetup s = sensitivity_setup(read_study_config(o.config), progress);
  int files = 0;
  const auto y = merge_shards(s, o.shards, "sensitivity merge", &files);
  prepare_out(o.out);
  json report = {{"command", "sensitivity merge"}, {"arthro_version", kVersion}, {"study_hash", s.design.hash}, {"shard_files", files}};
  report["analysis"] = analyse_and_write(fs::path(o.out), s.design, s.outputs, y);
  add_steps(report, progress);
  write_json((fs::path(o.out) / "sensitivity.json").string(), report);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  return 0;
}

int run_sweep(const SweepOptions& o, Verbosity verbosity) {
  optimize::parse_shard(o.shard);
  if (o.jobs < 0) throw InputError("--jobs must be >= 0 (0: all cores), got " + std::to_string(o.jobs));
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SweepSetup w = sweep_setup(read_study_config(o.config), o.table, progress);
  prepare_out(o.out);
  const fs::path out(o.out);
  json report = evaluate_shard(w.points, out, o.shard, o.jobs, "sweep", progress, verbosity);
  report["command"] = "sweep";
  report["rows"] = w.names.size();
  if (optimize::parse_shard(o.shard).count == 1) {
    write_sweep_csv(out / "sweep.csv", w, shard_outputs(w.points, out / report["shard_file"].get<std::string>()));
    report["sweep_file"] = "sweep.csv";
  }
  add_steps(report, progress);
  write_json((out / "sweep.json").string(), report);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (report["points_failed"].get<int>() > 0) {
    say(verbosity, std::to_string(report["points_failed"].get<int>()) + " rows failed (status in the shard file)");
    return 1;
  }
  return 0;
}

int run_sweep_merge(const SweepMergeOptions& o, Verbosity verbosity) {
  if (o.shards.empty()) throw InputError("sweep merge: give the shard folders to merge");
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const SweepSetup w = sweep_setup(read_study_config(o.config), o.table, progress);
  int files = 0;
  const auto y = merge_shards(w.points, o.shards, "sweep merge", &files);
  prepare_out(o.out);
  write_sweep_csv(fs::path(o.out) / "sweep.csv", w, y);
  json report = {{"command", "sweep merge"}, {"arthro_version", kVersion}, {"study_hash", w.points.design.hash}, {"shard_files", files},
                 {"rows", w.names.size()},   {"sweep_file", "sweep.csv"}};
  add_steps(report, progress);
  write_json((fs::path(o.out) / "sweep.json").string(), report);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  return 0;
}

}  // namespace arthro::pipeline
