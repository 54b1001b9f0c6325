#include "pipeline/optimize_commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/number_text.h"
#include "common/plot.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/version.h"
#include "export/write_part.h"
#include "mesh/mesh_io.h"
#include "optimize/fit.h"
#include "pipeline/implant_config.h"
#include "pipeline/internal/recording_json.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/internal/study.h"
#include "pipeline/joint_config.h"
#include "pipeline/report.h"
#include "pipeline/recording_io.h"
#include "pipeline/study_config.h"

namespace arthro::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace internal;

namespace {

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
  for (double x : e.x) r += "," + number_text(x);
  for (const std::string& t : kTerms) {
    const auto it = e.terms.find(t);
    const double v = t == "cost" ? e.cost : it == e.terms.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    r += "," + (std::isfinite(v) ? number_text(v) : std::string("nan"));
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

// The history's evaluation of the point the optimiser returned (the least cost for the NLopt
// methods, the last accepted step for levenberg_marquardt).
std::vector<optimize::Evaluation>::const_iterator returned_evaluation(const OptimizationRun& run) {
  return std::find_if(run.history.begin(), run.history.end(), [&](const optimize::Evaluation& e) { return e.x == run.result.x; });
}

// levenberg_marquardt's Jacobian at its end: its singular values (residual units per full range of
// each free parameter) and the parameter combination the residuals see least; null for the
// other methods.
json identifiability_json(const optimize::OptimizerResult& result, const optimize::ImplantObjective& objective) {
  if (result.jacobian_singular_values.empty()) return nullptr;
  json values = json::array(), weakest = json::object();
  for (double v : result.jacobian_singular_values) values.push_back(round_to(v, 6));
  const auto params = objective.family().parameters();
  for (std::size_t j = 0; j < result.weakest_direction.size(); ++j)
    weakest[params[static_cast<std::size_t>(objective.free()[j])].name] = round_to(result.weakest_direction[j], 4);
  return {{"jacobian_singular_values_per_range", values}, {"weakest_direction_fraction_of_range", weakest}};
}

// How the evaluations installed the implant (docs/optimize.md, "Install").
json installs_json(const optimize::ImplantObjective& objective) {
  const optimize::ImplantObjective::Installs i = objective.installs();
  return {{"region", i.region}, {"installs_in_region", i.in_region}, {"installs_on_whole_bone", i.whole_bone}};
}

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
  // The optimiser starts inside its box: a start outside it (a fit beyond the study's bounds) is
  // moved to the nearest bound, and said so.
  const auto params = objective.family().parameters();
  for (std::size_t j = 0; j < x0.size(); ++j)
    if (x0[j] < box.lower[j] || x0[j] > box.upper[j])
      progress.warn("start: " + params[static_cast<std::size_t>(objective.free()[j])].name + " = " + number_text(x0[j]) + " is outside the bounds [" +
                    number_text(box.lower[j]) + ", " + number_text(box.upper[j]) + "]: the optimiser starts at " +
                    number_text(std::clamp(x0[j], box.lower[j], box.upper[j])));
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

}  // namespace

int run_implant_fit(const ImplantFitOptions& o, Verbosity verbosity) {
  check_output(o.out, o.joint);
  if (!(o.region_mm >= 0.5 && o.region_mm <= 20)) throw InputError("--region-mm must be in [0.5, 20], got " + number_text(o.region_mm));
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const sim::JointSpec spec = load_joint_spec(o.joint);
  const auto& family = mesh::implant::family(o.family);
  const mesh::implant::Placement placement = placement_for(spec, family);
  const sim::BoneSpec& bone = bone_named(spec, spec.anatomy.roles.proximal);
  const TriMesh mesh = mesh::read_mesh(bone.mesh_file, bone.units);
  const std::vector<double> defaults = mesh::implant::default_values(family);
  optimize::FitResult fit;
  {
    auto step = progress.step("fit");
    fit = optimize::fit_family(family, articular_points(mesh, family, defaults, placement, o.region_mm * 1e-3), placement, defaults);
  }
  write_file_atomic(o.out, parameters_yaml(family, fit.values,
                                           "fitted to " + bone.name + " of " + o.joint + " (arthro implant fit): RMS " + number_text(round_to(fit.rms_m * 1e3, 4)) + " mm"));
  json report = {{"command", "implant fit"},           {"arthro_version", kVersion},
                 {"family", family.name()},            {"bone", bone.name},
                 {"parameters", parameters_json(family, fit.values)},
                 {"rms_mm", round_to(fit.rms_m * 1e3, 4)}, {"max_mm", round_to(fit.max_m * 1e3, 4)},
                 {"points_used", fit.points_used},     {"points_given", fit.points_given},
                 {"evaluations", fit.evaluations}};
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  say(verbosity, "fit RMS " + number_text(round_to(fit.rms_m * 1e3, 3)) + " mm over " + std::to_string(fit.points_used) + " points");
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
  config.optimizer.jobs = o.jobs;
  const OptimizationRun run = optimise(objective, config.optimizer, out / "history.csv", study.hash, objective.start(), progress, verbosity);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const std::vector<double> best = objective.values(run.result.x);
  const auto best_eval = returned_evaluation(run);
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
    write_recording(out / "implanted_recording", recording.meta, recording.runs,
                    {{"command", "optimize"}, {"arthro_version", kVersion}, {"model", sim::joint_model_name(spec.model)}});
    outputs["implant"] = "implant.stl";
    outputs["implanted_recording"] = "implanted_recording";
    outputs["implant_on_bone"] = "implant_on_bone.stl";
    outputs["implanted_bone"] = "implanted_bone.stl";
  }
  write_file_atomic(out / "best.yaml", parameters_yaml(*study.family, best, "optimum of " + o.config + " (arthro optimize), cost " + number_text(run.result.cost)));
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
                 {"model", sim::joint_model_name(study.spec.model)},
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
                 {"identifiability", identifiability_json(run.result, objective)},
                 {"optimise_time_s", round_to(seconds, 3)},
                 {"median_evaluation_time_s", median_time},
                 {"installation", installs_json(objective)},
                 {"evaluations_per_minute_per_core", fresh > 0 ? json(round_to(fresh / (seconds / 60.0) / cores, 3)) : json(nullptr)},
                 {"native", measure_json(study.native)},
                 {"implanted_final", measure_json(implanted)},
                 {"outputs", outputs}};
  if (study.fitted) report["fit"] = {{"rms_mm", round_to(study.fit.rms_m * 1e3, 4)}, {"points_used", study.fit.points_used}};
  finish_report(report, progress, out / "optimize.json", o.json_path);
  say(verbosity, "optimum cost " + number_text(round_to(run.result.cost, 4)) + " after " + std::to_string(run.result.evaluations) + " evaluations (" +
                run.result.stop_reason + ")");
  return 0;
}

int run_optimize_recover(const RecoverOptions& o, Verbosity verbosity) {
  StudyConfig config;
  if (o.joint.empty() && o.config.empty()) throw InputError("--joint: the joint the patient is built on is needed (or --config, whose joint is used)");
  if (!o.config.empty()) config = read_study_config(o.config);
  if (!o.joint.empty()) config.joint = o.joint;
  config.objective.measure_laxity = false;
  if (o.max_evaluations > 0) config.optimizer.max_evaluations = o.max_evaluations;
  config.optimizer.jobs = o.jobs;
  if (!o.free.empty()) config.objective.free = o.free;
  const ImplantParameters truth = read_implant_parameters(o.truth);
  config.objective.family = truth.family;
  check_out(o.out);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  sim::JointSpec spec = load_joint_spec(config.joint);
  spec.model = config.model;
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
  for (const auto& b : spec.anatomy.bones) h.update(bone_files_key(b));
  h.update(std::string("arthro ") + kVersion + "\n");
  for (const auto& n : config.objective.free) h.update(n + "\n");
  h.update(std::to_string(config.optimizer.max_evaluations));
  const fs::path out(o.out);
  const auto t0 = std::chrono::steady_clock::now();
  const OptimizationRun run = optimise(objective, config.optimizer, out / "history.csv", h.hex(), objective.start(), progress, verbosity);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<double> recovered = objective.values(run.result.x);
  const auto best_eval = returned_evaluation(run);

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
                 {"model", sim::joint_model_name(spec.model)},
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
                 {"identifiability", identifiability_json(run.result, objective)},
                 {"time_s", round_to(seconds, 3)},
                 {"noise_floor_cor_rms_mm", noise},
                 {"patient", measure_json(patient)},
                 {"native", measure_json(native)}};
  finish_report(report, progress, out / "recover.json", o.json_path);
  return 0;
}

}  // namespace arthro::pipeline
