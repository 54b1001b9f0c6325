#include "pipeline/internal/run_report.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "common/atomic_file.h"
#include "common/csv.h"
#include "common/error.h"
#include "common/progress.h"
#include "common/read_file.h"
#include "common/sha256.h"
#include "common/units.h"
#include "common/version.h"
#include "mesh/decimate.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/joint_commands.h"
#include "pipeline/joint_config.h"
#include "pipeline/recording_io.h"
#include "pipeline/report.h"
#include "pipeline/web_assets.h"

namespace arthro::pipeline {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kViewFaces = 15000;  ///< meshes of the 3D view are decimated to at most this

json load_json(const fs::path& file) {
  if (!fs::exists(file)) throw ProcessError("report: " + file.string() + " is missing (the stage that writes it did not finish)");
  try {
    return json::parse(read_file(file, "stage output"));
  } catch (const json::exception& e) {
    throw InputError(file.string(), "", std::string("damaged stage output, not valid JSON (rerun the stage with --force): ") + e.what());
  }
}

json value_or_null(const json& j, const char* key) { return j.is_object() && j.contains(key) ? j.at(key) : json(nullptr); }

// The kinematics a report compares, from an `arthro analyze` report.
json kinematics(const json& a) {
  json lax = json::object();
  const json given = value_or_null(a, "laxity_deg");
  if (given.is_object()) lax = given;
  json arms = json::object();
  for (const auto& [muscle, m] : a.at("moment_arms").items()) {
    json entry = {{"peak_cm", value_or_null(m, "excursion_peak_cm")}, {"peak_at_deg", value_or_null(m, "excursion_peak_at_deg")}};
    if (m.contains("murray_2002")) {
      entry["murray_2002"] = m["murray_2002"];
      entry["within_murray_range"] = value_or_null(m, "within_murray_range");
    }
    arms[muscle] = entry;
  }
  return {{"rom_deg", a.at("rom_deg")},
          {"rom_limited_by", a.at("rom_limited_by")},
          {"valgus_varus_range_deg", a.at("valgus_varus_range_deg")},
          {"cor_path_range_mm", a.at("cor_path_range_mm")},
          {"carrying_angle_deg", value_or_null(a, "carrying_angle_deg")},
          {"flexion_axis_translation_mm", value_or_null(a, "flexion_axis_translation_mm")},
          {"flexion_axis_rotation_deg", value_or_null(a, "flexion_axis_rotation_deg")},
          {"max_penetration_mm", a.at("max_penetration_mm")},
          {"laxity_deg", lax},
          {"moment_arms", arms}};
}

// The charts' curves from an analysis: valgus-varus per run, the COR path, moment arms.
json curves(const json& a) {
  json runs = json::object();
  for (const auto& [run, rows] : a.at("angle_curves").at("runs").items()) {
    json flexion = json::array(), valgus = json::array();
    for (const auto& r : rows) {
      flexion.push_back(r[0]);
      valgus.push_back(r[1]);
    }
    runs[run] = {{"flexion_deg", flexion}, {"valgus_deg", valgus}};
  }
  json cor = {{"flexion_deg", json::array()}, {"x_mm", json::array()}, {"y_mm", json::array()}, {"z_mm", json::array()}};
  for (const auto& p : a.at("cor_paths").at("helical_axis")) {
    cor["flexion_deg"].push_back(p[0]);
    cor["x_mm"].push_back(p[1]);
    cor["y_mm"].push_back(p[2]);
    cor["z_mm"].push_back(p[3]);
  }
  json arms = json::object();
  for (const auto& [muscle, m] : a.at("moment_arms").items()) {
    json flexion = json::array(), cm = json::array();
    for (const auto& p : m.at("curve")) {
      flexion.push_back(p[0]);
      cm.push_back(p[1]);
    }
    arms[muscle] = {{"flexion_deg", flexion}, {"moment_arm_cm", cm}};
  }
  return {{"valgus", runs}, {"reference_run", a.at("reference_run")}, {"cor", cor}, {"moment_arms", arms}};
}

// One optimisation evaluation per row of history.csv: [evaluation, cost, ok].
json history_rows(const fs::path& file) {
  const std::string text = read_file(file, "optimisation history");
  const auto nl = text.find('\n');
  const CsvTable t = parse_csv(nl == std::string::npos ? "" : text.substr(nl + 1), file.string());
  const int cost = t.column("cost"), status = t.column("status"), phase = t.column("phase");
  if (cost < 0 || status < 0) throw ProcessError(file.string() + ": no cost or status column");
  json rows = json::array();
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const double c = std::stod(row[static_cast<std::size_t>(cost)]);
    rows.push_back({static_cast<int>(r) + 1, std::isfinite(c) ? json(c) : json(nullptr), row[static_cast<std::size_t>(status)] == "ok",
                    phase >= 0 ? row[static_cast<std::size_t>(phase)] : std::string()});
  }
  return rows;
}

// What `arthro joint adapt` did in the joint stage (scans.adapt), from its adapt.json: the side,
// and per bone the fit (scale, residuals both ways, the smallest Jacobian), the seat on the bones
// placed before it, and the carried point that ended farthest off the patient's bone.
json adaptation(const json& a) {
  json bones = json::object();
  for (const auto& [name, b] : a.at("bones").items()) {
    json worst = nullptr;
    for (const auto& p : b.value("points", json::array())) {
      const double off = std::abs(p.at("patient_off_surface_mm").get<double>());
      if (worst.is_null() || off > worst["patient_off_surface_mm"].get<double>()) worst = {{"key", p.at("key")}, {"patient_off_surface_mm", off}};
    }
    const json seat = value_or_null(b, "seat");
    bones[name] = {{"scale", b.at("scale")},
                   {"volume_ratio", b.at("volume_ratio")},
                   {"residuals_mm", b.at("residuals_mm")},
                   {"min_jacobian", b.at("min_jacobian")},
                   {"seated_on", seat.is_object() ? seat.at("on") : json(nullptr)},
                   {"seat_gap_rms_mm", seat.is_object() ? seat.at("gap_rms_mm") : json(nullptr)},
                   {"points", b.value("points", json::array()).size()},
                   {"worst_point", worst}};
  }
  return {{"template", a.at("template")}, {"side", a.at("side")}, {"bounds_mm", a.at("bounds_mm")}, {"bones", bones}};
}

json flat_mesh(const TriMesh& mesh) {
  json V = json::array(), F = json::array();
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) V.push_back(round_to(mesh.V(v, k) * 1e3, 2));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) F.push_back(mesh.F(f, k));
  return {{"V_mm", V}, {"F", F}};
}

TriMesh for_view(const TriMesh& mesh) {
  if (mesh.num_faces() <= kViewFaces) return mesh;
  mesh::DecimateConfig d;
  d.cost = mesh::DecimateCost::garland_heckbert;
  d.target_faces = kViewFaces;
  Progress quiet;
  return mesh::decimate(mesh, d, quiet).mesh;
}

// The moving bones' poses over the reference run, `frames` of them from the end of settling.
json motion(const LoadedRecording& rec, const std::string& run_name, const std::vector<std::string>& bones, int frames) {
  const auto run = std::find_if(rec.runs.begin(), rec.runs.end(), [&](const sim::Run& r) { return r.name == run_name; });
  if (run == rec.runs.end() || run->recording.frames.empty()) throw ProcessError("report: the recording has no run '" + run_name + "'");
  const auto& all = run->recording.frames;
  std::size_t first = 0;
  while (first + 1 < all.size() && all[first].time_s < run->settle_end_s) ++first;
  json time = json::array(), poses = json::object();
  for (const auto& b : bones) poses[b] = json::array();
  const std::size_t n = all.size() - first;
  for (int i = 0; i < frames; ++i) {
    const std::size_t f = first + (n - 1) * static_cast<std::size_t>(i) / static_cast<std::size_t>(std::max(1, frames - 1));
    time.push_back(round_to(all[f].time_s, 4));
    for (const auto& b : bones) {
      const auto it = std::find(rec.meta.bodies.begin(), rec.meta.bodies.end(), b);
      const auto& X = all[f].bodies[static_cast<std::size_t>(it - rec.meta.bodies.begin())].X_WB;
      const Eigen::Quaterniond q(X.rotation());
      poses[b].push_back({round_to(X.translation().x() * 1e3, 3), round_to(X.translation().y() * 1e3, 3), round_to(X.translation().z() * 1e3, 3),
                          round_to(q.w(), 6), round_to(q.x(), 6), round_to(q.y(), 6), round_to(q.z(), 6)});
    }
  }
  return {{"time_s", time}, {"poses", poses}};
}

// The helical-axis COR path of an analysis in the world frame (the proximal bone is fixed).
json cor_world(const json& analysis, const LoadedRecording& rec, const std::string& run_name) {
  const auto run = std::find_if(rec.runs.begin(), rec.runs.end(), [&](const sim::Run& r) { return r.name == run_name; });
  const Eigen::Isometry3d X_WP = run->recording.frames.front().bodies[static_cast<std::size_t>(rec.meta.proximal)].X_WB;
  json pts = json::array();
  for (const auto& p : analysis.at("cor_paths").at("helical_axis")) {
    const Eigen::Vector3d p_A(p[1].get<double>() * 1e-3, p[2].get<double>() * 1e-3, p[3].get<double>() * 1e-3);
    const Eigen::Vector3d w = X_WP * (rec.meta.X_PA * p_A);
    pts.push_back({round_to(w.x() * 1e3, 3), round_to(w.y() * 1e3, 3), round_to(w.z() * 1e3, 3)});
  }
  return pts;
}

void copy_figure(const fs::path& from, const fs::path& figures, const std::string& name, json& list) {
  if (!fs::exists(from)) return;
  write_file_atomic(figures / name, read_file(from, "figure"));
  list.push_back("figures/" + name);
}

std::string escaped_for_script(std::string text) {
  // JSON inside <script>: "</" would end the element early.
  for (std::size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) text.replace(at, 2, "<\\/");
  return text;
}

}  // namespace

json write_run_report(const RunReportInputs& in) {
  const fs::path out = in.out, dir = in.dir;
  const fs::path rec_dir = out / "01-reconstruct", native_dir = out / "03-native", opt_dir = out / "04-optimize",
                 sens_dir = out / "05-sensitivity", export_dir = out / "06-export";
  const fs::path figures = dir / "figures";
  fs::create_directories(figures);

  // The implanted joint's motion, analysed like the native one.
  AnalyzeOptions a;
  a.dir = (opt_dir / "implanted_recording").string();
  a.json_path = (dir / "implanted_analysis.json").string();
  a.plots_dir = dir.string();
  run_analyze(a, Verbosity::quiet);
  const json native = load_json(native_dir / "analysis.json"), implanted = load_json(dir / "implanted_analysis.json");
  const json optimized = load_json(opt_dir / "optimize.json");

  json report = {{"command", "run"}, {"arthro_version", kVersion}, {"joint", native.at("joint")}, {"model", sim::joint_model_name(in.config.study.model)}};
  report["config"] = {{"file", in.config_file.string()}, {"sha256", sha256_file(in.config_file)}};
  json inputs = json::array(), stages = json::array();
  for (const auto& [name, s] : in.stages.items()) {
    (void)name;
    if (!s.is_object()) continue;
    const json files = s.value("inputs", json::object());
    for (const auto& [file, hash] : files.items()) inputs.push_back({{"stage", s["stage"]}, {"file", file}, {"sha256", hash}});
  }
  for (const char* name : {"reconstruct", "joint", "native", "optimize", "sensitivity", "export"}) {
    if (!in.stages.contains(name) || !in.stages[name].is_object()) continue;
    const json& s = in.stages[name];
    stages.push_back({{"stage", name}, {"status", s.value("status", "")}, {"seconds", value_or_null(s, "seconds")}, {"key", s.value("key", "")}});
  }
  std::sort(inputs.begin(), inputs.end(), [](const json& x, const json& y) { return x["file"].get<std::string>() < y["file"].get<std::string>(); });
  report["inputs"] = inputs;
  report["stages"] = stages;

  // Scan to mesh.
  json recon = json::object();
  for (const ScanInput& s : in.config.scans) {
    const json r = load_json(rec_dir / (s.bone + ".json"));
    json entry = {{"scan", s.scan.string()},
                  {"scan_points", r.at("input").at("points")},
                  {"faces", r.at("faces")},
                  {"closed_manifold", r.at("closed_manifold")},
                  {"self_intersections", r.at("self_intersections")},
                  {"volume_mm3", r.at("volume_mm3")},
                  {"scan_to_surface_mm", r.at("distance_to_reference_mm")}};
    if (!s.reference.empty()) {
      const json acc = load_json(rec_dir / (s.bone + "_accuracy.json"));
      entry["reference"] = s.reference.string();
      entry["to_reference_mm"] = acc.at("distance_to_reference_mm");
    }
    recon[s.bone] = entry;
  }
  report["reconstruction"] = recon;
  // The joint spec carried onto this patient's bones, when the run adapted it.
  report["adaptation"] = nullptr;
  if (in.stages.contains("joint") && in.stages["joint"].is_object() && in.stages["joint"].value("outputs", json::object()).contains("adapt"))
    report["adaptation"] = adaptation(load_json(out / "02-joint" / in.stages["joint"]["outputs"]["adapt"].get<std::string>()));
  report["native"] = kinematics(native);
  report["implanted"] = kinematics(implanted);
  // The native joint against the physiological elbow's published ranges (arthro analyze's table).
  report["native_targets"] = value_or_null(native, "elbow_targets");
  // ... and, when the native stage ran the other joint model too, that model's beside it.
  report["native_targets_beside"] = nullptr;
  if (in.stages.contains("native") && in.stages["native"].is_object()) {
    const json outputs = in.stages["native"].value("outputs", json::object());
    if (outputs.contains("beside")) {
      const json other = load_json(native_dir / outputs["beside"].at("analysis").get<std::string>());
      report["native_targets_beside"] = {{"model", outputs["beside"].at("model")}, {"targets", value_or_null(other, "elbow_targets")}};
    }
  }

  // Optimisation and the final implant.
  const std::string family_name = optimized.at("family");
  const auto& family = mesh::implant::family(family_name);
  json params = json::object();
  for (const auto& p : family.parameters())
    params[p.name] = {{"value", optimized.at("best").at(p.name)}, {"start", optimized.at("start").at(p.name)}, {"unit", p.unit}};
  report["parameters"] = params;
  report["optimization"] = {{"family", family_name},
                            {"algorithm", optimized.at("algorithm")},
                            {"evaluations", optimized.at("evaluations")},
                            {"failed_evaluations", optimized.at("failed_evaluations")},
                            {"cost", optimized.at("cost")},
                            {"terms", optimized.at("best_terms")},
                            {"stop_reason", optimized.at("stop_reason")},
                            {"fit_rms_mm", optimized.contains("fit") ? optimized["fit"]["rms_mm"] : json(nullptr)},
                            {"history", history_rows(opt_dir / "history.csv")}};
  if (in.config.sensitivity) {
    const json s = load_json(sens_dir / "sensitivity.json").at("analysis");
    json outputs = json::array();
    for (const auto& e : s.at("effects"))
      if (std::find(outputs.begin(), outputs.end(), e.at("output")) == outputs.end()) outputs.push_back(e.at("output"));
    report["sensitivity"] = {{"method", s.at("method")}, {"points", s.at("points")}, {"failed_points", s.at("failed_points")}, {"outputs", outputs}, {"effects", s.at("effects")}};
    if (s.contains("surrogate")) report["sensitivity"]["surrogate"] = s.at("surrogate");
  } else {
    report["sensitivity"] = nullptr;
  }
  json exported = json::object();
  for (const std::string& format : in.config.formats) {
    const json m = load_json(export_dir / ("implant_" + format + ".json"));
    const json& r = m.at("result");
    exported["implant." + format] = {{"sha256", m.at("output").at("sha256")},
                                     {"faces", r.at("faces")},
                                     {"volume_mm3", r.at("volume_mm3")},
                                     {"closed_manifold", r.at("closed_manifold")},
                                     {"printable", r.at("printable")},
                                     {"profile", value_or_null(r, "profile")}};
  }
  {
    const json b = load_json(export_dir / "implanted_bone.json");
    exported["implanted_bone.stl"] = {{"sha256", sha256_file(export_dir / "implanted_bone.stl")}, {"faces", value_or_null(b.at("result"), "faces")},
                                      {"volume_mm3", value_or_null(b.at("result"), "volume_mm3")},
                                      {"closed_manifold", value_or_null(b.at("result"), "closed_manifold")}};
  }
  report["export"] = exported;

  // Figures for documents.
  json figure_list = json::array();
  for (const char* f : {"valgus_varus", "cor_xy", "cor_xz", "cor_zy", "moment_arms"}) {
    copy_figure(native_dir / ("analyze." + std::string(f) + ".svg"), figures, std::string("native_") + f + ".svg", figure_list);
    copy_figure(dir / ("analyze." + std::string(f) + ".svg"), figures, std::string("implanted_") + f + ".svg", figure_list);
  }
  for (const char* f : {"convergence", "cor_paths", "valgus_varus", "moment_arms"})
    copy_figure(opt_dir / (std::string(f) + ".svg"), figures, std::string("optimum_") + f + ".svg", figure_list);
  if (in.config.sensitivity)
    for (const auto& o : report["sensitivity"]["outputs"]) copy_figure(sens_dir / ("sensitivity_" + o.get<std::string>() + ".svg"), figures, "sensitivity_" + o.get<std::string>() + ".svg", figure_list);
  report["figures"] = figure_list;

  // The 3D view: bones, the implant on the implanted bone, both motions, both COR paths.
  const LoadedRecording native_rec = read_recording(native_dir / "recording");
  const LoadedRecording implanted_rec = read_recording(opt_dir / "implanted_recording");
  const std::string proximal = native_rec.meta.bodies.at(static_cast<std::size_t>(native_rec.meta.proximal));
  json bones = json::array();
  std::vector<std::string> moving;
  const sim::JointSpec spec = load_joint_spec(in.config.study.joint, in.joint_sets);
  // A bone whose cartilage the native joint shaped is shown by that cartilage surface.
  const json native_build = load_json(native_dir / "recording" / "recording.json").value("build", json::object());
  for (const auto& b : spec.anatomy.bones) {
    const std::string shaped = native_build.contains(b.name) ? native_build[b.name].value("surface_mesh", std::string()) : std::string();
    const TriMesh mesh = for_view(shaped.empty() ? mesh::read_mesh(b.mesh_file, b.units) : mesh::read_mesh(native_dir / "recording" / shaped, LengthUnit::mm));
    bones.push_back({{"name", b.name}, {"mesh", flat_mesh(mesh)}, {"fixed", b.name == proximal}});
    if (b.name != proximal) moving.push_back(b.name);
  }
  json implanted_bone;
  {
    // The exported implanted bone: repaired and verified closed. The optimisation's own can carry
    // slivers of the boolean that its STL's float coordinates turn degenerate (on the sample,
    // 330 such faces and 2 non-manifold edges), which decimation refuses.
    const TriMesh bone = for_view(mesh::read_mesh(export_dir / "implanted_bone.stl", LengthUnit::mm));
    const TriMesh implant = mesh::read_mesh(opt_dir / "implant_on_bone.stl", LengthUnit::mm);
    const std::vector<double> d = mesh::point_to_mesh_distances(bone.V, implant);
    json metal = json::array();
    // Vertices on the implant's surface (decimation moves them by a fraction of this).
    for (double x : d) metal.push_back(x < 0.25e-3 ? 1 : 0);
    implanted_bone = {{"name", proximal + " (implanted)"}, {"mesh", flat_mesh(bone)}, {"implant_vertex", metal}};
  }
  const std::string native_run = native.at("reference_run"), implanted_run = implanted.at("reference_run");
  const json view = {{"bones", bones},
                     {"implanted_bone", implanted_bone},
                     {"proximal", proximal},
                     {"motion", {{"native", motion(native_rec, native_run, moving, in.config.playback_frames)},
                                 {"implanted", motion(implanted_rec, implanted_run, moving, in.config.playback_frames)}}},
                     {"cor_world_mm", {{"native", cor_world(native, native_rec, native_run)}, {"implanted", cor_world(implanted, implanted_rec, implanted_run)}}},
                     {"curves", {{"native", curves(native)}, {"implanted", curves(implanted)}}}};

  write_json((out / "report.json").string(), report);
  write_file_atomic(out / "report.html", report_html(report, view));
  return {{"report", "../report.json"}, {"html", "../report.html"}, {"figures", figure_list}, {"implanted_analysis", "implanted_analysis.json"}};
}

std::string report_html(const json& report, const json& view) {
  std::string h;
  h += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"generator\" content=\"arthro " + std::string(kVersion) + "\">\n";
  h += "<title>arthro report: " + report.value("joint", std::string("joint")) + "</title>\n";
  h += "<style>\n" + std::string(report_css()) + "</style>\n";
  // Console errors and uncaught exceptions are kept where a test (or a reader) can see them.
  h += "<script>window.arthroErrors=[];window.addEventListener('error',function(e){window.arthroErrors.push(String(e.message));});"
       "(function(){var ce=console.error;console.error=function(){window.arthroErrors.push(Array.prototype.join.call(arguments,' '));ce.apply(console,arguments);};})();</script>\n";
  h += "</head>\n<body>\n<main id=\"app\"><noscript>This report needs JavaScript for its charts and 3D view; the numbers are in report.json.</noscript></main>\n";
  h += "<script type=\"application/json\" id=\"report-data\">" + escaped_for_script(report.dump()) + "</script>\n";
  h += "<script type=\"application/json\" id=\"view-data\">" + escaped_for_script(view.dump()) + "</script>\n";
  h += "<!-- plotly.js (https://plotly.com/javascript/), bundled from npm:\n" + std::string(plotly_licence()) + "-->\n";
  h += "<script>\n" + std::string(plotly_js()) + "\n</script>\n";
  h += "<script>\n" + std::string(report_js()) + "\n</script>\n";
  h += "</body>\n</html>\n";
  return h;
}

}  // namespace arthro::pipeline
