#include "pipeline/study_config.h"

#include <cmath>

#include "common/error.h"
#include "common/number_text.h"
#include "common/read_file.h"
#include "mesh/implant/family.h"
#include "pipeline/internal/yaml_reader.h"

namespace arthro::pipeline {

namespace {

using internal::Reader;
constexpr double kDeg = M_PI / 180.0;

void check_parameter_names(Reader& r, const char* key, const std::vector<std::string>& names, const mesh::implant::Family& family) {
  for (const std::string& n : names)
    if (mesh::implant::parameter_index(family, n) < 0) r.fail(r.raw(key), key, "'" + n + "' is not a parameter of " + family.name());
}

}  // namespace

namespace {
StudyConfig parse_study(const YAML::Node& root, const std::string& text, const std::string& name, const std::filesystem::path& base,
                        const std::vector<std::string>& other_sections);
}  // namespace

StudyConfig parse_study_config(const std::string& text, const std::string& name, const std::filesystem::path& base,
                               const std::vector<std::string>& other_sections) {
  const YAML::Node root = internal::load_yaml(text, name);
  if (!root || root.IsNull()) throw InputError(name, "line 1", "empty study config: expected at least 'joint:'");
  return internal::guard_yaml(name, [&] { return parse_study(root, text, name, base, other_sections); });
}

namespace {

StudyConfig parse_study(const YAML::Node& root, const std::string& text, const std::string& name, const std::filesystem::path& base,
                        const std::vector<std::string>& other_sections) {
  StudyConfig c;
  c.file = name;
  c.text = text;
  Reader top(root, name, "");
  for (const auto& section : other_sections) top.has(section.c_str());
  c.joint = base / top.required_text("joint");
  if (top.has("model")) {
    const std::string model = top.text("model", "equilibrium");
    if (model != "equilibrium" && model != "dynamic") top.fail(top.raw("model"), "model", "expected equilibrium or dynamic, got '" + model + "'");
    c.model = model == "dynamic" ? sim::JointModel::dynamic : sim::JointModel::equilibrium;
  }

  Reader implant = top.child("implant");
  auto& o = c.objective;
  o.family = implant.text("family", o.family);
  const mesh::implant::Family* family = nullptr;
  try {
    family = &mesh::implant::family(o.family);
  } catch (const InputError& e) {
    implant.fail(implant.raw("family"), "family", e.what());
  }
  c.start = implant.text("start", c.start);
  if (c.start != "fit" && c.start != "defaults") c.start = (base / c.start).string();
  o.free = implant.names("free");
  check_parameter_names(implant, "free", o.free, *family);
  if (implant.has_child("bounds")) {
    Reader bounds = implant.child("bounds");
    for (const auto& p : family->parameters()) {
      if (!bounds.has(p.name.c_str())) continue;
      const std::vector<double> range = bounds.numbers(p.name.c_str(), {}, p.lower, p.upper);
      if (range.size() != 2 || !(range[0] < range[1]))
        bounds.fail(bounds.raw(p.name.c_str()), p.name, "expected [lower, upper] with lower < upper, inside the family's bounds");
      o.bounds[p.name] = {range[0], range[1]};
    }
    bounds.done();
  }
  o.edge_m = implant.number("edge_mm", o.edge_m * 1e3, 0.2, 5) * 1e-3;
  c.final_edge_mm = implant.number("final_edge_mm", c.final_edge_mm, 0.05, 5);
  c.fit_region_mm = implant.number("fit_region_mm", c.fit_region_mm, 0.5, 20);
  o.seat_clearance_m = implant.number("seat_clearance_mm", o.seat_clearance_m * 1e3, 0, 2) * 1e-3;
  o.max_seat_m = implant.number("max_seat_mm", o.max_seat_m * 1e3, 0, 20) * 1e-3;
  implant.done();

  Reader opt = top.child("optimize");
  auto& s = c.optimizer;
  s.algorithm = opt.text("algorithm", s.algorithm);
  try {
    optimize::check_algorithm(s.algorithm);
  } catch (const InputError& e) {
    opt.fail(opt.raw("algorithm"), "algorithm", e.what());
  }
  s.polish = opt.text("polish", s.polish);
  try {
    optimize::check_algorithm(s.polish, true);
    if (optimize::is_global(s.polish)) throw InputError("polish must be a local method");
  } catch (const InputError& e) {
    opt.fail(opt.raw("polish"), "polish", e.what());
  }
  s.max_evaluations = opt.integer("max_evaluations", s.max_evaluations, 1, 1000000);
  s.max_time_s = opt.number("max_time_s", s.max_time_s, 0, 1e7);
  s.x_tolerance = opt.number("x_tolerance", s.x_tolerance, 0, 1);
  s.f_tolerance = opt.number("f_tolerance", s.f_tolerance, 0, 1e6);
  s.initial_step = opt.number("initial_step", s.initial_step, 1e-4, 1);
  s.gradient_step = opt.number("gradient_step", s.gradient_step, 1e-9, 0.5);
  s.global_fraction = opt.number("global_fraction", s.global_fraction, 0.01, 1);
  s.seed = static_cast<std::uint64_t>(opt.integer("seed", static_cast<int>(s.seed), 0, 2147483647));
  s.failure_penalty = opt.number("failure_penalty", s.failure_penalty, 0, 1e9);
  opt.done();

  Reader cost = top.child("cost");
  auto& w = o.weights;
  w.cor_rms_per_mm = cost.number("cor_rms_per_mm", w.cor_rms_per_mm, 0, 1e6);
  w.tracking_rms_per_mm = cost.number("tracking_rms_per_mm", w.tracking_rms_per_mm, 0, 1e6);
  w.orientation_rms_per_deg = cost.number("orientation_rms_per_deg", w.orientation_rms_per_deg, 0, 1e6);
  w.rom_deficit_per_deg = cost.number("rom_deficit_per_deg", w.rom_deficit_per_deg, 0, 1e6);
  w.laxity_per_deg = cost.number("laxity_per_deg", w.laxity_per_deg, 0, 1e6);
  w.penetration_per_mm = cost.number("penetration_per_mm", w.penetration_per_mm, 0, 1e6);
  const std::vector<double> band = cost.numbers("laxity_band_deg", {o.laxity_low_rad / kDeg, o.laxity_high_rad / kDeg}, 0, 45);
  if (band.size() != 2 || !(band[0] < band[1])) cost.fail(cost.raw("laxity_band_deg"), "laxity_band_deg", "expected [low, high] with low < high");
  o.laxity_low_rad = band[0] * kDeg;
  o.laxity_high_rad = band[1] * kDeg;
  o.laxity_load_N = cost.number("laxity_load_N", o.laxity_load_N, 0.1, 200);
  o.penetration_allowance_m = cost.number("penetration_allowance_mm", o.penetration_allowance_m * 1e3, 0, 10) * 1e-3;
  o.cor_step_rad = cost.number("cor_step_deg", o.cor_step_rad / kDeg, 0.5, 30) * kDeg;
  o.min_overlap_rad = cost.number("min_overlap_deg", o.min_overlap_rad / kDeg, 5, 170) * kDeg;
  o.cor_trim_rad = cost.number("cor_trim_deg", o.cor_trim_rad / kDeg, 0, 60) * kDeg;
  o.cor_window_rad = cost.number("cor_window_deg", o.cor_window_rad / kDeg, 2, 60) * kDeg;
  if (cost.has("rom_target_deg")) {
    const std::vector<double> rom = cost.numbers("rom_target_deg", {}, -60, 200);
    if (rom.size() != 2 || !(rom[0] < rom[1])) cost.fail(cost.raw("rom_target_deg"), "rom_target_deg", "expected [extension, flexion] with extension < flexion");
    o.explicit_rom_rad = {rom[0] * kDeg, rom[1] * kDeg};
  }
  cost.done();

  Reader sens = top.child("sensitivity");
  auto& ss = c.sensitivity;
  if (sens.has("method")) {
    try {
      ss.method = optimize::parse_sensitivity_method(sens.text("method", "sobol"));
    } catch (const InputError& e) {
      sens.fail(sens.raw("method"), "method", e.what());
    }
  }
  ss.samples = sens.integer("samples", ss.samples, 2, 1000000);
  ss.levels = sens.integer("levels", ss.levels, 2, 100);
  ss.degree = sens.integer("degree", ss.degree, 1, 12);
  if (ss.levels % 2 != 0) sens.fail(sens.raw("levels"), "levels", "must be even");
  ss.step_fraction = sens.number("step_fraction", ss.step_fraction, 1e-6, 0.5);
  ss.seed = static_cast<std::uint64_t>(sens.integer("seed", static_cast<int>(ss.seed), 0, 2147483647));
  ss.bootstrap = sens.integer("bootstrap", ss.bootstrap, 0, 100000);
  ss.confidence = sens.number("confidence", ss.confidence, 0.5, 0.999);
  o.measure_laxity = sens.boolean("laxity", false);
  c.factors = sens.names("factors");
  check_parameter_names(sens, "factors", c.factors, *family);
  if (ss.method == optimize::SensitivityMethod::pce) {
    const std::size_t k = !c.factors.empty() ? c.factors.size() : !o.free.empty() ? o.free.size() : family->parameters().size();
    const std::size_t terms = optimize::pce_terms(k, ss.degree);
    if (static_cast<std::size_t>(ss.samples) <= terms)
      sens.fail(sens.raw("samples"), "samples",
                std::to_string(ss.samples) + " runs cannot fit the " + std::to_string(terms) + " terms of degree " + std::to_string(ss.degree) + " in " +
                    std::to_string(k) + " factors: give more than the terms (two to three times is usual) or lower 'degree'");
  }
  const std::string nominal = sens.text("nominal", "");
  if (!nominal.empty()) c.nominal = (base / nominal).string();
  sens.done();
  top.done();
  return c;
}

}  // namespace

StudyConfig read_study_config(const std::filesystem::path& file) {
  return parse_study_config(read_file(file, "study config"), file.string(), file.parent_path());
}

std::string study_defaults_yaml() {
  const optimize::ObjectiveSettings o;
  const optimize::OptimizerSettings s;
  const optimize::StudySettings ss;
  const StudyConfig c;
  auto n = [](double x) { return number_text(x); };
  std::string y = "# arthro optimize / sensitivity study: every key with its default\n";
  y += "joint: joint.yaml                  # the native joint spec (required; relative to this file)\n";
  y += std::string("model: ") + (c.model == sim::JointModel::dynamic ? "dynamic" : "equilibrium") + "                # joint model of every simulation: equilibrium (poses smooth in the implant) or dynamic (Bullet, the thesis' method)\n";
  y += "implant:\n";
  y += "  family: " + o.family + "           # implant family (arthro implant defaults --family NAME)\n";
  y += "  start: " + c.start + "                       # fit (to the native bone), defaults, or a parameter file\n";
  y += "  free: []                         # parameters the optimiser varies (empty: all)\n";
  y += "  bounds: {}                       # narrower [lower, upper] per parameter, e.g. {trochlear_sulcus_radius_mm: [8, 9.8]}: the optimiser's box and the sensitivity ranges\n";
  y += "  edge_mm: " + n(o.edge_m * 1e3) + "                       # implant mesh edge while optimising\n";
  y += "  final_edge_mm: " + n(c.final_edge_mm) + "               # edge of the implant written at the optimum\n";
  y += "  fit_region_mm: " + n(c.fit_region_mm) + "                 # bone vertices this close to the start surface are fitted\n";
  y += "  seat_clearance_mm: " + n(o.seat_clearance_m * 1e3) + "           # forearm pushed off the implant to this clearance\n";
  y += "  max_seat_mm: " + n(o.max_seat_m * 1e3) + "                   # more than this: the evaluation fails\n";
  y += "optimize:\n";
  y += "  algorithm: " + s.algorithm + "              # bobyqa cobyla neldermead sbplx (local); slsqp mma lbfgs (local, gradients by differences); levenberg_marquardt (least squares on the cost terms' residuals); direct_l crs2 isres (global)\n";
  y += "  polish: " + s.polish + "                 # local method after a global one (none: no polish)\n";
  y += "  max_evaluations: " + std::to_string(s.max_evaluations) + "\n";
  y += "  max_time_s: " + n(s.max_time_s) + "                    # 0: no limit\n";
  y += "  x_tolerance: " + n(s.x_tolerance) + "               # fraction of each parameter's range\n";
  y += "  f_tolerance: " + n(s.f_tolerance) + "                   # cost change (0: off)\n";
  y += "  initial_step: " + n(s.initial_step) + "                # fraction of each parameter's range\n";
  y += "  gradient_step: " + n(s.gradient_step) + "             # slsqp mma lbfgs: central-difference step (levenberg_marquardt: forward-difference Jacobian step), fraction of each parameter's range\n";
  y += "  global_fraction: " + n(s.global_fraction) + "             # share of the evaluations a global method may use\n";
  y += "  seed: " + std::to_string(s.seed) + "\n";
  y += "  failure_penalty: " + n(s.failure_penalty) + "            # cost of an evaluation that failed\n";
  y += "cost:\n";
  y += "  cor_rms_per_mm: " + n(o.weights.cor_rms_per_mm) + "                # RMS distance of the COR paths at matched flexion\n";
  y += "  tracking_rms_per_mm: " + n(o.weights.tracking_rms_per_mm) + "           # RMS distance of the moving bones at the joint centre, matched flexion\n";
  y += "  orientation_rms_per_deg: " + n(o.weights.orientation_rms_per_deg) + "       # RMS angle between the moving bones' orientations, matched flexion\n";
  y += "  rom_deficit_per_deg: " + n(o.weights.rom_deficit_per_deg) + "        # ROM lost against the native (or rom_target_deg)\n";
  y += "  laxity_per_deg: " + n(o.weights.laxity_per_deg) + "                # laxity at 90 deg outside the band (> 0 runs the laxity protocol)\n";
  y += "  penetration_per_mm: " + n(o.weights.penetration_per_mm) + "            # bone-bone penetration beyond the allowance\n";
  y += "  laxity_band_deg: [" + n(o.laxity_low_rad / kDeg) + ", " + n(o.laxity_high_rad / kDeg) + "]\n";
  y += "  laxity_load_N: " + n(o.laxity_load_N) + "\n";
  y += "  penetration_allowance_mm: " + n(o.penetration_allowance_m * 1e3) + "\n";
  y += "  cor_step_deg: " + n(o.cor_step_rad / kDeg) + "\n";
  y += "  min_overlap_deg: " + n(o.min_overlap_rad / kDeg) + "              # the COR paths must share this much flexion (after trimming)\n";
  y += "  cor_trim_deg: " + n(o.cor_trim_rad / kDeg) + "                 # left out at each end of the shared flexion range\n";
  y += "  cor_window_deg: " + n(o.cor_window_rad / kDeg) + "               # rotation each helical axis spans\n";
  y += "  # rom_target_deg: [0, 140]      # an explicit ROM target instead of the native ROM\n";
  y += "sensitivity:\n";
  y += "  method: " + optimize::method_name(ss.method) + "                  # local, morris, sobol, pce (Sobol indices from a polynomial chaos surrogate)\n";
  y += "  samples: " + std::to_string(ss.samples) + "                     # sobol: base samples N (N(k+2) runs); morris: trajectories (r(k+1) runs); pce: runs (more than the terms)\n";
  y += "  levels: " + std::to_string(ss.levels) + "                        # morris grid levels (even)\n";
  y += "  degree: " + std::to_string(ss.degree) + "                        # pce: total degree (C(k + degree, degree) terms)\n";
  y += "  step_fraction: " + n(ss.step_fraction) + "             # local: finite-difference step, fraction of the range\n";
  y += "  seed: " + std::to_string(ss.seed) + "\n";
  y += "  bootstrap: " + std::to_string(ss.bootstrap) + "                  # confidence intervals (sobol, pce: of the indices; morris: of mu*)\n";
  y += "  confidence: " + n(ss.confidence) + "\n";
  y += "  laxity: false                    # also measure laxity at 30 and 90 deg (runs the laxity protocol: 3 sweeps)\n";
  y += "  factors: []                      # parameters varied (empty: implant.free)\n";
  y += "  # nominal: best.yaml             # local method's point (default: the start)\n";
  return y;
}

}  // namespace arthro::pipeline
