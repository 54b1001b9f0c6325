#include "pipeline/joint_commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/plot.h"
#include "common/version.h"
#include "pipeline/internal/recording_json.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/joint_config.h"
#include "pipeline/recording_io.h"
#include "pipeline/report.h"
#include "mesh/mesh_io.h"
#include "sim/cartilage.h"
#include "sim/joint_analysis.h"

namespace arthro::pipeline {

using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Where the shaped cartilage's axis comes from: recording.json's name and simulate's phrase.
struct AxisSource {
  const char *name, *phrase;
};
AxisSource axis_source(sim::CartilageAxis::Source s) {
  switch (s) {
    case sim::CartilageAxis::Source::fitted: return {"fitted", "fitted"};
    case sim::CartilageAxis::Source::articular_surface: return {"articular_surface", "the articular surface's"};
    case sim::CartilageAxis::Source::spec: return {"spec", "the spec's"};
    case sim::CartilageAxis::Source::frame: break;
  }
  return {"frame", "the proximal frame's Z through the joint centre"};
}

// Murray et al. 2002 experimental elbow-flexion moment arms (thesis Table 7.1): mean peak and
// range [cm], angle of peak and its range [deg]. The sample's muscles carry these names.
struct MurrayRow {
  const char* muscle;
  double mean_cm, lo_cm, hi_cm, angle_deg, angle_lo_deg, angle_hi_deg;
};
constexpr MurrayRow kMurray[] = {
    {"brachioradialis", 7.7, 7.0, 9.0, 108, 100, 118},
    {"biceps", 4.7, 4.2, 5.4, 88, 80, 93},
    {"extensor_carpi_radialis_longus", 3.2, 2.6, 4.5, 106, 99, 115},
    {"brachialis", 2.6, 2.1, 3.0, 88, 76, 102},
    {"pronator_teres", 1.7, 1.3, 2.0, 100, 94, 113},
    {"triceps", -2.3, -2.8, -1.8, 44, 1, 62},
};
const MurrayRow* murray(const std::string& muscle) {
  for (const auto& row : kMurray)
    if (muscle == row.muscle) return &row;
  return nullptr;
}

double mm(double m) { return round_to(m * 1e3, 3); }
double deg(double rad) { return round_to(rad / kDeg, 3); }

// The physiological elbow's kinematics (issue 20's table; docs/kinematics.md): each quantity
// the analysis measures on a passive sweep, its published value, the source work's (the
// thesis' model), the target range, and whether the joint meets it. A quantity the run did not
// measure has a null value and met; a quantity without a target range has a null met.
struct ElbowTarget {
  const char* quantity;
  std::vector<const char*> key;  // path into the analyze report
  const char* unit;
  double low, high;              // the target range (NaN: no target)
  const char* target, *published, *source_work;
};
json elbow_targets(const json& report) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<ElbowTarget> rows = {
      {"passive ROM, extension", {"rom_deg", "extension"}, "deg", -5, 5, "0 ± 5", "about 0 (normal 0–146)", ""},
      {"passive ROM, flexion", {"rom_deg", "flexion"}, "deg", 135, 145, "140 ± 5", "about 146 (normal 0–146)", ""},
      {"unloaded valgus-varus range", {"valgus_varus_range_deg"}, "deg", -inf, 10, "≤ 10", "", "9.5"},
      {"unloaded valgus-varus reversals over 0.5°", {"valgus_varus_reversals"}, "", -inf, 1, "≤ 1 (smooth, no oscillation)", "", ""},
      {"carrying angle at extension", {"carrying_angle_deg"}, "deg", 5, 17, "5–17", "11.6 ± 3.2 men, 16.7 ± 2.6 women (Van Roy 2005)", ""},
      {"COR path range (helical axes, sagittal)", {"cor_path_range_mm"}, "mm", -inf, 3, "≤ 3", "1.4–2.0 (Bottlang 2000)", "3.0"},
      {"flexion axis translation", {"flexion_axis_translation_mm"}, "mm", nan, nan, "", "1.4–2.0 (Bottlang 2000)", ""},
      {"flexion axis rotation", {"flexion_axis_rotation_deg"}, "deg", -inf, 6, "≤ 6", "2.6–5.7 (Bottlang 2000)", ""},
      {"laxity at 90° under 7 N", {"laxity_deg", "load_7N", "at_90_deg"}, "deg", 1, 6, "1–6", "2.7 ± 1.5", "4.5"},
  };
  auto find = [&](const std::vector<const char*>& key) -> json {
    const json* at = &report;
    for (const char* k : key) {
      if (!at->is_object() || !at->contains(k)) return nullptr;
      at = &(*at)[k];
    }
    return at->is_number() ? *at : json(nullptr);
  };
  json out = json::array();
  for (const auto& t : rows) {
    const json v = find(t.key);
    json met = nullptr;
    if (v.is_number() && !std::isnan(t.low)) met = v.get<double>() >= t.low && v.get<double>() <= t.high;
    auto given = [](const char* text) { return *text ? json(text) : json(nullptr); };
    out.push_back({{"quantity", t.quantity}, {"value", v}, {"unit", t.unit}, {"target", given(t.target)}, {"published", given(t.published)},
                   {"source_work", given(t.source_work)}, {"met", met}});
  }
  // The laxity envelope is widest below 40° of flexion (Bottlang 2000).
  const json l30 = find({"laxity_deg", "load_7N", "at_30_deg"}), l90 = find({"laxity_deg", "load_7N", "at_90_deg"});
  out.push_back({{"quantity", "laxity under 7 N at 30° minus at 90°"},
                 {"value", l30.is_number() && l90.is_number() ? json(round_to(l30.get<double>() - l90.get<double>(), 3)) : json(nullptr)},
                 {"unit", "deg"},
                 {"target", "> 0"},
                 {"published", "widest below 40° (Bottlang 2000)"},
                 {"source_work", nullptr},
                 {"met", l30.is_number() && l90.is_number() ? json(l30.get<double>() > l90.get<double>()) : json(nullptr)}});
  // Moment-arm peaks (tendon excursion) inside Murray 2002's ranges, value and angle.
  if (report.contains("moment_arms"))
    for (const auto& [muscle, m] : report.at("moment_arms").items()) {
      const MurrayRow* row = murray(muscle);
      if (!row) continue;
      std::ostringstream published;
      published << row->lo_cm << " to " << row->hi_cm << " cm at " << row->angle_lo_deg << "–" << row->angle_hi_deg << "° (Murray 2002)";
      json value = nullptr;
      if (m.at("excursion_peak_cm").is_number()) {
        std::ostringstream v;
        v << m.at("excursion_peak_cm").get<double>() << " cm at " << m.at("excursion_peak_at_deg").get<double>() << "°";
        value = v.str();
      }
      out.push_back({{"quantity", "moment-arm peak, " + muscle},
                     {"value", value},
                     {"unit", ""},
                     {"target", "inside, value and angle"},
                     {"published", published.str()},
                     {"source_work", nullptr},
                     {"met", m.contains("within_murray_range") ? m.at("within_murray_range") : json(nullptr)}});
    }
  return out;
}

// The guard's distance (sim::centre_displacement_m) at its largest over a run's recorded frames
// (the guard sees every step; the frames are a lower bound of what it saw).
double max_displacement_m(const sim::Joint& joint, const sim::Run& run) {
  double d = 0;
  for (const sim::State& s : run.recording.frames)
    d = std::max(d, sim::centre_displacement_m(joint, s.bodies[static_cast<std::size_t>(joint.proximal)].X_WB, s.bodies[static_cast<std::size_t>(joint.distal)].X_WB));
  return d;
}

std::vector<double> scaled(const std::vector<double>& v, double s) {
  std::vector<double> out;
  for (double x : v) out.push_back(x * s);
  return out;
}

std::vector<double> pick(const std::vector<double>& v, const std::vector<std::size_t>& idx) {
  std::vector<double> out;
  for (std::size_t i : idx) out.push_back(v[i]);
  return out;
}

}  // namespace

int run_simulate(const SimulateOptions& o, Verbosity verbosity) {
  const sim::Protocol protocol = sim::parse_protocol(o.protocol);
  if (o.out_dir.empty()) throw InputError("--out: a recording folder is required");
  const std::filesystem::path out(o.out_dir);
  std::error_code ec;
  if (std::filesystem::exists(out, ec) && !std::filesystem::is_directory(out, ec)) throw InputError(o.out_dir, "", "--out exists and is not a folder");
  if (!out.parent_path().empty() && !std::filesystem::is_directory(out.parent_path(), ec))
    throw InputError(o.out_dir, "", "--out: the parent folder does not exist");
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.spec);

  sim::JointSpec spec = load_joint_spec(o.spec, o.sets);
  if (!o.model.empty()) spec.model = sim::parse_joint_model(o.model, "--model");
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const sim::Joint joint = sim::build_joint(spec, progress);
  const auto start = std::chrono::steady_clock::now();
  const std::vector<sim::Run> runs = sim::run_protocol(joint, protocol, progress);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  double simulated = 0;
  for (const auto& r : runs) simulated += r.recording.frames.empty() ? 0.0 : r.recording.frames.back().time_s;
  json build = json::object();
  for (std::size_t i = 0; i < joint.model.bodies.size(); ++i) {
    const auto& b = joint.model.bodies[i];
    build[b.name] = {{"contact_faces", joint.contact_faces[i]}, {"shell_spheres", joint.shell_spheres[i]}, {"mass_kg", b.fixed ? 0.0 : round_to(b.mass_kg, 6)}};
    if (const sim::ShellFidelity& f = joint.shell_fidelity[i]; f.points > 0)
      build[b.name]["shell_fidelity"] = {{"points", f.points},
                                         {"mean_abs_mm", mm(f.mean_abs_m)},
                                         {"p99_abs_mm", mm(f.p99_abs_m)},
                                         {"max_abs_mm", mm(f.max_abs_m)},
                                         {"deepest_valley_mm", mm(f.deepest_valley_m)},
                                         {"highest_bump_mm", mm(f.highest_bump_m)},
                                         {"uncovered_fraction", round_to(f.uncovered_fraction, 6)}};
    if (const sim::CartilageReport& c = joint.cartilage[i]; c.conformed)
      build[b.name]["conforming_cartilage"] = {{"region_vertices", c.vertices},
                                               {"conforming_vertices", c.conforming},
                                               {"at_min", c.at_min},
                                               {"at_max", c.at_max},
                                               {"area_fraction", round_to(c.area_fraction, 6)},
                                               {"thickness_min_mm", mm(c.thickness_min_m)},
                                               {"thickness_mean_mm", mm(c.thickness_mean_m)},
                                               {"thickness_max_mm", mm(c.thickness_max_m)},
                                               {"interference_mm", mm(c.interference_m)},
                                               {"bone_cut_vertices", c.cut},
                                               {"bone_cut_max_mm", mm(c.cut_max_m)},
                                               {"bone_filled_vertices", c.filled},
                                               {"bone_fill_max_mm", mm(c.fill_max_m)}};
  }
  // The attachments the spec put on the flexion axis, and how far each moved to it.
  if (!joint.axis_attachments.empty()) {
    nlohmann::json moved = nlohmann::json::array();
    for (const sim::AxisAttachment& a : joint.axis_attachments) moved.push_back({{"where", a.where}, {"moved_mm", mm(a.moved_m)}});
    build["attachments_on_axis"] = moved;
  }
  // The shaped cartilage's axis in the proximal bone's frame (written, and printed below).
  const Eigen::Isometry3d X_PW = joint.model.bodies[static_cast<std::size_t>(joint.proximal)].X_WB.inverse();
  const Eigen::Vector3d axis_point_P = X_PW * joint.cartilage_axis.axis.point, axis_direction_P = X_PW.linear() * joint.cartilage_axis.axis.direction;
  if (const sim::CartilageAxis& a = joint.cartilage_axis; a.measured()) {
    const Eigen::Vector3d& p = axis_point_P;
    const Eigen::Vector3d& d = axis_direction_P;
    build["cartilage_axis"] = {{"point_mm", {mm(p.x()), mm(p.y()), mm(p.z())}},
                               {"direction", {round_to(d.x(), 6), round_to(d.y(), 6), round_to(d.z(), 6)}},
                               {"source", axis_source(a.source).name},
                               {"angle_from_frame_deg", round_to(a.angle_from_frame_rad * 180.0 / M_PI, 4)},
                               {"offset_from_centre_mm", mm(a.offset_from_centre_m)},
                               {"spread_mm", mm(a.spread_m)},
                               {"spread_about_frame_axis_mm", mm(a.spread_frame_m)},
                               {"points", a.points},
                               {"evaluations", a.evaluations}};
  }
  const bool ef = spec.model == sim::JointModel::dynamic && spec.dynamic.contact == sim::DynamicContact::elastic_foundation;
  // How the bones met: the equilibrium model always, the dynamic model as its spec says.
  const std::string contact = spec.model == sim::JointModel::dynamic && !ef ? "shell" : "elastic_foundation";
  // And how its chains pulled: the equilibrium model's wrapping chain is the whole-length law;
  // without wrapping its tissues run straight through their via points.
  std::string chains = spec.equilibrium.wrap ? "whole_length" : "straight";
  if (spec.model == sim::JointModel::dynamic) chains = spec.dynamic.chains == sim::DynamicChains::segments ? "segments" : "whole_length";
  json extra = {{"spec", o.spec},
                {"model", sim::joint_model_name(spec.model)},
                {"contact", contact},
                {"chains", chains},
                {"build", build},
                {"initial_gap_mm", mm(joint.initial_gap_m)},
                {"simulated_s", round_to(simulated, 6)},
                {"time_step_s", spec.dynamic.solver.time_step_s},
                {"rate_hz", spec.output.rate_hz}};
  std::filesystem::create_directories(out);
  // A bone whose cartilage was shaped, or whose articular surface was replaced, as the contact
  // saw it: its cartilage surface, for the report's 3D view.
  for (std::size_t i = 0; i < spec.anatomy.bones.size(); ++i) {
    const sim::BoneSpec& b = spec.anatomy.bones[i];
    if (!joint.cartilage[i].conformed && !b.installs_articular_surface()) continue;
    const std::string file = "surface_" + b.name + ".stl";
    mesh::write_mesh(out / file, sim::cartilage_surface(*joint.contact_B[i], b.cartilage_m));
    extra["build"][b.name]["surface_mesh"] = file;
  }
  write_recording(out, sim::joint_meta(joint, protocol), runs, extra);

  json report = {{"command", "simulate"},
                 {"arthro_version", kVersion},
                 {"protocol", o.protocol},
                 {"model", sim::joint_model_name(spec.model)},
                 {"contact", contact},
                 {"chains", chains},
                 {"out", o.out_dir},
                 {"runs", json::array()},
                 {"simulated_s", round_to(simulated, 6)},
                 {"wall_s", round_to(wall, 3)},
                 {"real_time_factor", round_to(simulated / std::max(wall, 1e-9), 2)},
                 {"initial_gap_mm", mm(joint.initial_gap_m)}};
  for (const auto& r : runs)
    report["runs"].push_back({{"name", r.name}, {"frames", r.recording.frames.size()}, {"load_N", r.load_N}, {"max_displacement_mm", mm(max_displacement_m(joint, r))}});
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (o.json_path != "-" && verbosity != Verbosity::quiet) {
    std::printf("%s: %zu run(s), %.2f s simulated in %.2f s wall (%.1fx real time), initial cartilage gap %.3f mm\n", o.protocol.c_str(), runs.size(),
                simulated, wall, simulated / std::max(wall, 1e-9), joint.initial_gap_m * 1e3);
    if (ef)
      std::printf("contact: elastic foundation on the cartilage layers (the equilibrium model's law, damping %g s); the shells only meet tissue nodes\n",
                  spec.dynamic.contact_damping_s);
    else if (spec.model == sim::JointModel::dynamic)
      for (std::size_t i = 0; i < joint.model.bodies.size(); ++i)
        if (const sim::ShellFidelity& f = joint.shell_fidelity[i]; f.points > 0)
          std::printf("contact shell of %s: %d spheres; against its cartilage surface over the articular region: |deviation| mean %.3f mm, p99 %.3f mm, max %.3f mm (deepest valley %.3f mm), %.1f %% uncovered\n",
                      joint.model.bodies[i].name.c_str(), joint.shell_spheres[i], f.mean_abs_m * 1e3, f.p99_abs_m * 1e3, f.max_abs_m * 1e3, f.deepest_valley_m * 1e3,
                      100.0 * f.uncovered_fraction);
    for (std::size_t i = 0; i < joint.cartilage.size(); ++i)
      if (const sim::CartilageReport& c = joint.cartilage[i]; c.conformed)
        std::printf("cartilage of %s shaped to its partners: %d of %d articular vertices (%.1f %% of the area), thickness %.2f-%.2f mm (mean %.2f), %d at the thinnest, %d at the thickest; "
                    "interference %.3f mm; bone cut back at %d vertices, by up to %.3f mm; built up at %d, by up to %.3f mm\n",
                    joint.model.bodies[i].name.c_str(), c.conforming, c.vertices, 100.0 * c.area_fraction, c.thickness_min_m * 1e3, c.thickness_max_m * 1e3,
                    c.thickness_mean_m * 1e3, c.at_min, c.at_max, c.interference_m * 1e3, c.cut, c.cut_max_m * 1e3, c.filled, c.fill_max_m * 1e3);
    if (const sim::CartilageAxis& a = joint.cartilage_axis; a.measured()) {
      const Eigen::Vector3d p = axis_point_P * 1e3, &d = axis_direction_P;
      std::printf("flexion axis of the shaped cartilage (%s): %.2f deg and %.2f mm from the proximal frame's axis through the joint centre; "
                  "the partner's distance varies over the arc by %.3f mm on average at %d vertices (%.3f mm about the frame's axis); "
                  "in the proximal bone's frame axis: {point_mm: [%.4f, %.4f, %.4f], direction: [%.6f, %.6f, %.6f]}\n",
                  axis_source(a.source).phrase, a.angle_from_frame_rad * 180.0 / M_PI, a.offset_from_centre_m * 1e3,
                  a.spread_m * 1e3, a.points, a.spread_frame_m * 1e3, p.x(), p.y(), p.z(), d.x(), d.y(), d.z());
    }
    if (!joint.axis_attachments.empty()) {
      std::string list;
      for (const sim::AxisAttachment& a : joint.axis_attachments) {
        char moved[32];
        std::snprintf(moved, sizeof moved, " %.2f mm", a.moved_m * 1e3);
        if (!list.empty()) list += ", ";
        list += a.where;
        list += moved;
      }
      std::printf("attachments put on the flexion axis (%s), moved from the spec's points by: %s\n",
                  joint.cartilage_axis.measured() ? "the shaped cartilage's" : axis_source(joint.cartilage_axis.source).phrase, list.c_str());
    }
    std::printf("recording: %s\n", (out / "recording.json").c_str());
  }
  return 0;
}

int run_analyze(const AnalyzeOptions& o, Verbosity verbosity) {
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, "");
  std::string plots_dir = o.plots_dir;
  if (plots_dir.empty()) plots_dir = !o.json_path.empty() && o.json_path != "-" ? std::filesystem::path(o.json_path).parent_path().string() : o.dir;
  if (plots_dir.empty()) plots_dir = ".";
  std::error_code ec;
  if (!o.no_plots && !std::filesystem::is_directory(plots_dir, ec)) throw InputError(plots_dir, "", "plots folder does not exist");

  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  LoadedRecording rec;
  {
    auto step = progress.step("read recording");
    rec = read_recording(o.dir);
  }
  const std::string& model = rec.model;
  const double smoothing_s = std::isnan(o.smoothing_s) ? (model == "equilibrium" ? 0.0 : 0.05) : o.smoothing_s;
  sim::JointReport r;
  {
    auto step = progress.step("analyze");
    sim::AnalysisOptions options;
    options.cor.window_rad = o.cor_window_deg * kDeg;
    options.smoothing_s = smoothing_s;
    r = sim::analyze_joint(rec.meta, rec.runs, options);
  }

  json report = {{"command", "analyze"},
                 {"arthro_version", kVersion},
                 {"recording", o.dir},
                 {"joint", rec.meta.joint_name},
                 {"protocol", rec.meta.protocol},
                 {"model", model},
                 {"options", {{"cor_window_deg", o.cor_window_deg}, {"smoothing_s", smoothing_s}}}};
  report["max_penetration_mm"] = mm(r.max_penetration_m);
  report["max_penetration_at"] = r.max_penetration_where;
  std::vector<Plot> plots;
  if (!r.reference_run.empty()) {
    report["reference_run"] = r.reference_run;
    report["rom_deg"] = {{"extension", deg(r.rom.extension_rad)}, {"flexion", deg(r.rom.flexion_rad)}};
    report["rom_limited_by"] = {{"extension", r.rom.extension.limited_by}, {"flexion", r.rom.flexion.limited_by}};
    auto limit = [](const sim::RomResult::End& e) {
      json j = {{"tissue", round_to(e.tissue_moment_Nm, 4)}, {"contact", round_to(e.contact_moment_Nm, 4)}, {"bulk", round_to(e.bulk_moment_Nm, 4)}};
      if (!e.tissue.empty()) j["largest_tissue"] = {{"name", e.tissue}, {"moment_Nm", round_to(e.largest_tissue_moment_Nm, 4)}};
      return j;
    };
    report["rom_limit_moments_Nm"] = {{"flexion", limit(r.rom.flexion)}, {"extension", limit(r.rom.extension)}};
    report["valgus_varus_range_deg"] = deg(r.valgus_range_rad);
    report["valgus_varus_reversals"] = r.valgus_reversals;
    report["internal_rotation_range_deg"] = deg(r.internal_range_rad);
    report["carrying_angle_deg"] = deg(r.carrying_angle_rad);
    // Bottlang 2000's measures of the finite helical axes over the flexing branch.
    report["flexion_axis_translation_mm"] = mm(r.flexion_axis.translation_m);
    report["flexion_axis_rotation_deg"] = deg(r.flexion_axis.rotation_rad);
    report["flexion_axis"] = {{"axes", r.flexion_axis.axes}, {"skipped", r.flexion_axis.skipped}};
    json cor = json::object();
    for (std::size_t k = 0; k < r.cor.size(); ++k)
      cor[r.cor[k].method] = {{"range_3d_mm", mm(r.cor_range[k].range_3d_m)},
                              {"range_sagittal_mm", mm(r.cor_range[k].range_sagittal_m)},
                              {"points", r.cor[k].points.size()},
                              {"skipped", r.cor[k].skipped},
                              {"planar", r.cor[k].planar}};
    report["cor"] = cor;
    // The paths themselves: [flexion_deg, x_mm, y_mm, z_mm] in the humerus anatomical frame.
    json paths = json::object();
    for (const auto& path : r.cor) {
      json pts = json::array();
      for (const auto& pt : path.points) pts.push_back({deg(pt.flexion), mm(pt.p_A.x()), mm(pt.p_A.y()), mm(pt.p_A.z())});
      paths[path.method] = pts;
    }
    report["cor_paths"] = paths;
    json curves = json::object();
    for (const auto& [name, ra] : r.angles) {
      json rows = json::array();
      for (const std::size_t i : ra.flexing)
        rows.push_back({deg(ra.flexion[i]), deg(ra.valgus[i]), deg(ra.internal[i]), std::isfinite(ra.pronation[i]) ? json(deg(ra.pronation[i])) : json()});
      curves[name] = rows;
    }
    report["angle_curves"] = {{"columns", {"flexion_deg", "valgus_deg", "internal_deg", "pronation_deg"}}, {"runs", curves}};
    // The contract's single number: the finite helical axis path in the sagittal plane.
    report["cor_path_range_mm"] = mm(r.cor_range[3].range_sagittal_m);
    json arms = json::object(), arms_detail = json::object();
    for (const auto& c : r.moment_arms) {
      if (c.excursion_peak.found) arms[c.muscle] = {{"value", round_to(c.excursion_peak.value * 100, 3)}, {"at_flexion_deg", deg(c.excursion_peak.at)}};
      json d = {{"excursion_peak_cm", c.excursion_peak.found ? json(round_to(c.excursion_peak.value * 100, 3)) : json()},
                {"excursion_peak_at_deg", c.excursion_peak.found ? json(deg(c.excursion_peak.at)) : json()},
                {"perpendicular_peak_cm", c.perpendicular_peak.found ? json(round_to(c.perpendicular_peak.value * 100, 3)) : json()},
                {"perpendicular_peak_at_deg", c.perpendicular_peak.found ? json(deg(c.perpendicular_peak.at)) : json()}};
      if (const MurrayRow* m = murray(c.muscle)) {
        d["murray_2002"] = {{"peak_cm", m->mean_cm}, {"peak_range_cm", {m->lo_cm, m->hi_cm}}, {"angle_deg", m->angle_deg}, {"angle_range_deg", {m->angle_lo_deg, m->angle_hi_deg}}};
        if (c.excursion_peak.found) {
          const double v = c.excursion_peak.value * 100, at = c.excursion_peak.at / kDeg;
          d["within_murray_range"] = v >= m->lo_cm && v <= m->hi_cm && at >= m->angle_lo_deg && at <= m->angle_hi_deg;
        }
      }
      json curve = json::array();
      for (std::size_t i = 0; i < c.flexion.size(); ++i)
        if (std::isfinite(c.excursion_m[i])) curve.push_back({deg(c.flexion[i]), round_to(c.excursion_m[i] * 100, 4)});
      d["curve"] = curve;  // [flexion_deg, excursion moment arm cm]
      arms_detail[c.muscle] = d;
    }
    report["moment_arm_peak_cm"] = arms;
    report["moment_arms"] = arms_detail;
    json lax = json::object();
    for (const auto& l : r.laxity) {
      std::ostringstream key;
      key << "load_" << l.load_N << "N";
      json entry = json::object();
      for (const auto& x : l.at_angles) {
        std::ostringstream name;
        name << "at_" << std::lround(x.flexion_rad / kDeg) << "_deg";
        const std::string at = name.str();
        entry[at] = deg(x.mean_rad);
        entry["valgus_" + at] = deg(x.valgus_rad);
        entry["varus_" + at] = deg(x.varus_rad);
      }
      // At 90 deg always (null where the sweeps did not reach it).
      auto or_null = [](double rad) { return std::isfinite(rad) ? json(deg(rad)) : json(); };
      entry["at_90_deg"] = or_null(l.at_rad);
      entry["valgus_at_90_deg"] = or_null(l.valgus_at_rad);
      entry["varus_at_90_deg"] = or_null(l.varus_at_rad);
      lax[key.str()] = entry;
    }
    report["laxity_deg"] = lax;

    // Plots.
    Plot vv{"valgus_varus", "Valgus-varus angle vs flexion (flexing branch)", "flexion [deg]", "valgus (+) / varus (-) [deg]", false, false, {}};
    for (const auto& [name, ra] : r.angles)
      if (ra.flexing.size() > 2) vv.series.push_back({name, scaled(pick(ra.flexion, ra.flexing), 1 / kDeg), scaled(pick(ra.valgus, ra.flexing), 1 / kDeg)});
    plots.push_back(vv);
    const char* axes[3][2] = {{"X anterior [mm]", "Y proximal [mm]"}, {"X anterior [mm]", "Z lateral [mm]"}, {"Z lateral [mm]", "Y proximal [mm]"}};
    const int comp[3][2] = {{0, 1}, {0, 2}, {2, 1}};
    const char* names[3] = {"cor_xy", "cor_xz", "cor_zy"};
    for (int p = 0; p < 3; ++p) {
      Plot cp{names[p], std::string("COR path in the humerus frame (") + axes[p][0] + " / " + axes[p][1] + ")", axes[p][0], axes[p][1], false, false, {}};
      for (const auto& path : r.cor) {
        Series s{path.method, {}, {}};
        for (const auto& pt : path.points) s.x.push_back(pt.p_A[comp[p][0]] * 1e3), s.y.push_back(pt.p_A[comp[p][1]] * 1e3);
        cp.series.push_back(s);
      }
      plots.push_back(cp);
    }
    Plot ma{"moment_arms", "Moment arms vs flexion (excursion; boxes: Murray 2002 peak ranges)", "flexion [deg]", "moment arm [cm]", false, false, {}};
    int colour = 0;
    for (const auto& c : r.moment_arms) {
      ma.series.push_back({c.muscle, scaled(c.flexion, 1 / kDeg), scaled(c.excursion_m, 100), false, colour});
      if (const MurrayRow* m = murray(c.muscle))
        ma.series.push_back({"Murray", {m->angle_lo_deg, m->angle_hi_deg, m->angle_hi_deg, m->angle_lo_deg, m->angle_lo_deg},
                             {m->lo_cm, m->lo_cm, m->hi_cm, m->hi_cm, m->lo_cm}, true, colour});
      ++colour;
    }
    if (!r.moment_arms.empty()) plots.push_back(ma);
    if (!r.laxity.empty()) {
      Plot lp{"laxity", "Laxity: loaded minus unloaded valgus angle", "flexion [deg]", "change [deg]", false, false, {}};
      for (const auto& l : r.laxity) {
        std::ostringstream n;
        n << l.load_N << " N";
        lp.series.push_back({"valgus " + n.str(), scaled(l.flexion, 1 / kDeg), scaled(l.valgus_rad, 1 / kDeg)});
        lp.series.push_back({"varus " + n.str(), scaled(l.flexion, 1 / kDeg), scaled(l.varus_rad, 1 / kDeg)});
      }
      plots.push_back(lp);
    }
  }
  json plot_files = json::array();
  std::vector<std::pair<std::string, std::string>> svgs;
  if (!o.no_plots)
    for (const auto& p : plots) {
      const std::string file = (std::filesystem::path(plots_dir) / ("analyze." + p.name + ".svg")).string();
      svgs.emplace_back(file, plot_svg(p));
      plot_files.push_back(file);
    }
  report["plots"] = plot_files;
  if (!r.reference_run.empty()) report["elbow_targets"] = elbow_targets(report);
  add_steps(report, progress);
  for (const auto& [file, svg] : svgs) write_file_atomic(file, svg);
  if (!o.json_path.empty()) write_json(o.json_path, report);

  if (o.json_path != "-" && verbosity != Verbosity::quiet) {
    std::printf("joint %s, protocol %s\n", rec.meta.joint_name.c_str(), rec.meta.protocol.c_str());
    std::printf("max bone penetration      %8.3f mm  (%s)\n", r.max_penetration_m * 1e3, r.max_penetration_where.c_str());
    if (!r.reference_run.empty()) {
      std::printf("ROM                       %8.2f .. %.2f deg  (extension limited by %s; flexion by %s)\n", r.rom.extension_rad / kDeg,
                  r.rom.flexion_rad / kDeg, r.rom.extension.limited_by.c_str(), r.rom.flexion.limited_by.c_str());
      std::printf("valgus-varus range        %8.3f deg  (%d reversals over 0.5 deg)\n", r.valgus_range_rad / kDeg, r.valgus_reversals);
      std::printf("internal-external range   %8.3f deg  (the forearm's turn about its long axis)\n", r.internal_range_rad / kDeg);
      std::printf("carrying angle            %8.3f deg  (valgus at the extension end)\n", r.carrying_angle_rad / kDeg);
      std::printf("flexion axis              %8.3f mm translation, %.3f deg rotation  (%d helical axes)\n", r.flexion_axis.translation_m * 1e3,
                  r.flexion_axis.rotation_rad / kDeg, r.flexion_axis.axes);
      for (std::size_t k = 0; k < r.cor.size(); ++k)
        std::printf("COR %-12s range   %8.3f mm sagittal, %.3f mm 3-D  (%zu points, %d skipped)\n", r.cor[k].method.c_str(), r.cor_range[k].range_sagittal_m * 1e3,
                    r.cor_range[k].range_3d_m * 1e3, r.cor[k].points.size(), r.cor[k].skipped);
      for (const auto& c : r.moment_arms) {
        const MurrayRow* m = murray(c.muscle);
        std::printf("moment arm %-32s peak %7.2f cm at %6.1f deg", c.muscle.c_str(), c.excursion_peak.value * 100, c.excursion_peak.at / kDeg);
        if (m) std::printf("  (Murray %.1f..%.1f cm at %.0f..%.0f deg)", m->lo_cm, m->hi_cm, m->angle_lo_deg, m->angle_hi_deg);
        std::printf("\n");
      }
      for (const auto& l : r.laxity)
        for (const auto& x : l.at_angles)
          std::printf("laxity %5.1f N at %3.0f deg  %8.3f deg (valgus %+.3f, varus %+.3f)\n", l.load_N, x.flexion_rad / kDeg, x.mean_rad / kDeg, x.valgus_rad / kDeg,
                      x.varus_rad / kDeg);
      int met = 0, judged = 0;
      for (const auto& t : report["elbow_targets"])
        if (t["met"].is_boolean()) ++judged, met += t["met"].get<bool>();
      std::printf("physiological elbow targets met: %d of %d (elbow_targets in the JSON report)\n", met, judged);
    }
  }
  return 0;
}

}  // namespace arthro::pipeline
