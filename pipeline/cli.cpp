// The arthro command line: parses flags, runs a stage, writes outputs and reports, and maps
// errors to the exit codes of DESIGN.md (0 ok, 1 ProcessError, 2 InputError or usage).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/file_name.h"
#include "common/version.h"
#include "export/process_profile.h"
#include "mesh/implant/family.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/point_cloud_io.h"
#include "mesh/scan_sim.h"
#include "mesh/scan_to_surface.h"
#include "pipeline/config.h"
#include "pipeline/display.h"
#include "pipeline/export_commands.h"
#include "pipeline/implant_commands.h"
#include "pipeline/optimize_commands.h"
#include "pipeline/study_config.h"
#include "pipeline/imaging_commands.h"
#include "pipeline/joint_commands.h"
#include "pipeline/report.h"
#include "pipeline/validate_command.h"
#include "sim/validation.h"

namespace arthro::pipeline {

namespace {

using nlohmann::json;

constexpr double kMm = 1e3;

struct GlobalOptions {
  bool quiet = false;
  bool verbose = false;
  Verbosity verbosity() const { return quiet ? Verbosity::quiet : (verbose ? Verbosity::verbose : Verbosity::normal); }
};

json distance_json(const mesh::DistanceStats& d) {
  return {{"mean", round_to(d.mean_m * kMm, 6)}, {"p99", round_to(d.p99_m * kMm, 6)}, {"max", round_to(d.max_m * kMm, 6)}, {"samples", d.samples}};
}

json metrics_json(const mesh::MeshMetrics& m) {
  return {{"faces", m.faces},
          {"vertices", m.vertices},
          {"closed_manifold", m.topology.closed_manifold()},
          {"self_intersections", m.self_intersections},
          {"components", m.topology.components},
          {"boundary_edges", m.topology.boundary_edges},
          {"non_manifold_edges", m.topology.non_manifold_edges},
          {"non_manifold_vertices", m.topology.non_manifold_vertices},
          {"inconsistent_edges", m.topology.inconsistent_edges},
          {"volume_mm3", round_to(m.volume_m3 * 1e9, 4)},
          {"area_mm2", round_to(m.area_m2 * 1e6, 4)},
          {"min_angle_deg", round_to(m.min_angle_rad / kDegToRad, 4)},
          {"max_aspect_ratio", round_to(m.max_aspect_ratio, 4)},
          {"mean_aspect_ratio", round_to(m.mean_aspect_ratio, 4)},
          {"bbox_mm", {{"min", {m.bbox_min_m.x() * kMm, m.bbox_min_m.y() * kMm, m.bbox_min_m.z() * kMm}},
                       {"max", {m.bbox_max_m.x() * kMm, m.bbox_max_m.y() * kMm, m.bbox_max_m.z() * kMm}}}}};
}

void print_summary(const mesh::MeshMetrics& m, const std::string& label) {
  std::fprintf(stderr, "%s: %lld faces, %lld vertices, closed 2-manifold: %s, self-intersections: %lld, volume %.1f mm^3\n", label.c_str(),
               static_cast<long long>(m.faces), static_cast<long long>(m.vertices), m.topology.closed_manifold() ? "yes" : "no",
               static_cast<long long>(m.self_intersections), m.volume_m3 * 1e9);
}

bool is_point_format(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == "xyz" || ext == "txt" || ext == "asc" || ext == "pts" || ext == "pcd" || ext == "igs" || ext == "iges";
}

std::vector<std::string> unit_names() { return {"mm", "m", "in"}; }

// --profile and its overrides, the same on every command that checks printability.
void add_profile_options(CLI::App* command, ProfileOptions& profile, const std::string& what) {
  std::vector<std::string> names;
  std::string list;
  for (const auto& p : exporter::process_profiles()) {
    names.push_back(p.name);
    list += (list.empty() ? "" : ", ") + p.name;
  }
  command->add_option("--profile", profile.name, what + ": " + list)->check(CLI::IsMember(names));
  command->add_option("--min-wall-mm", profile.min_wall_mm, "override the profile's minimum wall thickness");
  command->add_option("--min-feature-mm", profile.min_feature_mm, "override the profile's minimum feature size");
  command->add_option("--layer-mm", profile.layer_mm, "override the profile's layer thickness");
}

// --- reconstruct ------------------------------------------------------------------------

struct ReconstructOptions {
  std::string scan, out, config, json_path, units = "mm", out_units = "mm", method;
  int target_faces = -1;
  bool ascii = false;
};

int run_reconstruct(const ReconstructOptions& o, const GlobalOptions& g) {
  mesh::ScanToSurfaceConfig config;
  if (!o.config.empty()) load_config(o.config, config);
  if (o.target_faces >= 0) config.decimate.target_faces = o.target_faces;
  if (!o.method.empty()) config.reconstruct.method = o.method == "poisson" ? mesh::ReconstructionMethod::poisson : mesh::ReconstructionMethod::advancing_front;
  check_output(o.out, o.scan);
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.scan);
  const std::string ext = lower_extension(o.out);
  if (ext != "stl" && ext != "ply" && ext != "obj" && ext != "off") throw InputError(o.out, "", "output must be .stl, .ply, .obj or .off");

  ProgressDisplay display(g.verbosity());
  Progress progress(display.observer());
  const LengthUnit unit = parse_length_unit(o.units, "--units");
  PointCloud scan;
  {
    auto step = progress.step("read");
    scan = mesh::read_point_cloud(o.scan, unit, progress);
  }
  display.info("read " + std::to_string(scan.size()) + " points from " + o.scan + (scan.has_normals() ? " (with normals)" : " (no normals)"));
  mesh::ScanToSurfaceResult result = mesh::scan_to_surface(scan, config, progress);
  {
    auto step = progress.step("write");
    mesh::MeshWriteOptions write;
    write.unit = parse_length_unit(o.out_units, "--out-units");
    write.ascii_stl = o.ascii;
    write.header = std::string("arthro ") + kVersion + " reconstruct";
    mesh::write_mesh(o.out, result.mesh, write);
  }
  if (g.verbosity() != Verbosity::quiet) print_summary(result.metrics, o.out);
  if (!o.json_path.empty()) {
    json report = metrics_json(result.metrics);
    report["command"] = "reconstruct";
    report["arthro_version"] = kVersion;
    report["input"] = {{"file", o.scan}, {"units", o.units}, {"points", scan.size()}, {"normals_given", scan.has_normals()}};
    report["output"] = {{"file", o.out}, {"units", o.out_units}};
    report["distance_to_reference_mm"] = distance_json(result.scan_to_mesh);
    report["distance_reference"] = "cleaned scan points to the output surface";
    report["cleanup"] = {{"input_points", result.cleanup.input_points},
                         {"outliers_removed", result.cleanup.outliers_removed},
                         {"plane_outliers_removed", result.cleanup.plane_outliers_removed},
                         {"simplified_away", result.cleanup.simplified_away},
                         {"normals_estimated", result.cleanup.normals_estimated},
                         {"unoriented_removed", result.cleanup.normals_unoriented_removed},
                         {"average_spacing_mm", round_to(result.cleanup.average_spacing_m * kMm, 6)}};
    report["fixes"] = result.fixes;
    report["config"] = config_json(config);
    add_steps(report, progress);
    write_json(o.json_path, report);
  }
  return 0;
}

// --- scan-sim ---------------------------------------------------------------------------

struct ScanSimOptions {
  std::string mesh, out, units = "mm", out_units = "mm";
  double noise_mm = 0.05, hole_radius_mm = 1.5, outliers = 0.01;
  int points = 30000, holes = 3;
  bool no_normals = false;
  std::uint64_t seed = 1;
};

int run_scan_sim(const ScanSimOptions& o, const GlobalOptions& g) {
  check_output(o.out, o.mesh);
  ProgressDisplay display(g.verbosity());
  Progress progress(display.observer());
  const LengthUnit unit = parse_length_unit(o.units, "--units");
  const TriMesh mesh = mesh::read_mesh(o.mesh, unit);
  mesh::warn_if_unit_looks_wrong(mesh.V, unit, o.mesh, progress);
  mesh::ScanSimConfig config;
  config.points = o.points;
  config.noise_m = o.noise_mm * 1e-3;
  config.outlier_fraction = o.outliers;
  config.holes = o.holes;
  config.hole_radius_m = o.hole_radius_mm * 1e-3;
  config.normals = !o.no_normals;
  config.seed = o.seed;
  const PointCloud scan = mesh::simulate_scan(mesh, config);
  mesh::write_point_cloud(o.out, scan, parse_length_unit(o.out_units, "--out-units"));
  if (g.verbosity() != Verbosity::quiet)
    std::fprintf(stderr, "%s: %lld points (%s normals)\n", o.out.c_str(), static_cast<long long>(scan.size()), scan.has_normals() ? "with" : "without");
  return 0;
}

// --- metrics ----------------------------------------------------------------------------

struct MetricsOptions {
  std::string mesh, reference, json_path, units = "mm", reference_units;
  int samples = 200000;
  std::uint64_t seed = 1;
};

int run_metrics(const MetricsOptions& o, const GlobalOptions& g) {
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.mesh);
  ProgressDisplay display(g.verbosity());
  Progress progress(display.observer());
  const LengthUnit unit = parse_length_unit(o.units, "--units");
  const TriMesh mesh = mesh::read_mesh(o.mesh, unit);
  mesh::warn_if_unit_looks_wrong(mesh.V, unit, o.mesh, progress);
  mesh::MeshMetrics metrics;
  {
    auto step = progress.step("metrics");
    metrics = mesh::mesh_metrics(mesh);
  }
  json report = metrics_json(metrics);
  report["command"] = "metrics";
  report["arthro_version"] = kVersion;
  report["file"] = o.mesh;
  if (!o.reference.empty()) {
    auto step = progress.step("distance");
    const LengthUnit ref_unit = parse_length_unit(o.reference_units.empty() ? o.units : o.reference_units, "--reference-units");
    TriMesh ref;
    bool points_only = is_point_format(o.reference);
    PointCloud cloud;
    if (points_only) {
      cloud = mesh::read_point_cloud(o.reference, ref_unit, progress);
    } else {
      ref = mesh::read_mesh(o.reference, ref_unit, /*allow_no_faces=*/true);
      mesh::warn_if_unit_looks_wrong(ref.V, ref_unit, o.reference, progress);
      if (ref.empty()) { points_only = true; cloud.P = ref.V; }
    }
    if (points_only) {
      const auto to_mesh = mesh::distance_stats(mesh::point_to_mesh_distances(cloud.P, mesh));
      report["distance_to_reference_mm"] = distance_json(to_mesh);
      report["distance_reference"] = {{"file", o.reference}, {"kind", "points"}, {"direction", "reference points to mesh surface"}};
    } else {
      const auto d = mesh::mesh_to_mesh_distance(mesh, ref, o.samples, o.seed);
      report["distance_to_reference_mm"] = distance_json(d.both);
      report["distance_mesh_to_reference_mm"] = distance_json(d.forward);
      report["distance_reference_to_mesh_mm"] = distance_json(d.backward);
      report["distance_reference"] = {{"file", o.reference}, {"kind", "mesh"}, {"direction", "both ways, pooled; max is the symmetric Hausdorff distance"}};
    }
  }
  add_steps(report, progress);
  if (!o.json_path.empty()) write_json(o.json_path, report);
  if (o.json_path != "-" && g.verbosity() != Verbosity::quiet) {
    print_summary(metrics, o.mesh);
    if (report.contains("distance_to_reference_mm")) {
      const auto& d = report["distance_to_reference_mm"];
      std::fprintf(stderr, "distance to %s: mean %.4f mm, p99 %.4f mm, max %.4f mm\n", o.reference.c_str(), d["mean"].get<double>(), d["p99"].get<double>(),
                   d["max"].get<double>());
    }
  }
  return 0;
}

}  // namespace

int main_cli(int argc, char** argv) {
  CLI::App app{"arthro: scan-to-implant pipeline for custom orthopaedic implants"};
  app.require_subcommand(0, 1);
  app.fallthrough();  // -q/-v/--version also after the subcommand
  GlobalOptions g;
  bool version = false;
  app.add_flag("--version", version, "print the version and exit");
  app.add_flag("-q,--quiet", g.quiet, "print only errors on stderr");
  app.add_flag("-v,--verbose", g.verbose, "also print each step's time on stderr");

  ReconstructOptions rec;
  auto* reconstruct = app.add_subcommand("reconstruct", "scanned point cloud -> closed, repaired, decimated surface mesh");
  reconstruct->add_option("SCAN", rec.scan, "point cloud: .xyz .ply .pcd .off .igs")->required();
  reconstruct->add_option("--out", rec.out, "output mesh: .stl .ply .obj .off")->required();
  reconstruct->add_option("--config", rec.config, "YAML config (see 'arthro config defaults')");
  reconstruct->add_option("--target-faces", rec.target_faces, "decimate to this many faces (overrides decimate.target_faces; 0 = no decimation target)")
      ->check(CLI::Range(0, 100000000));
  reconstruct->add_option("--method", rec.method, "reconstruction method (overrides reconstruct.method)")->check(CLI::IsMember({"poisson", "advancing_front"}));
  reconstruct->add_option("--units", rec.units, "unit of the scan's coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  reconstruct->add_option("--out-units", rec.out_units, "unit of the written mesh")->check(CLI::IsMember(unit_names()))->capture_default_str();
  reconstruct->add_flag("--ascii", rec.ascii, "write ASCII STL instead of binary");
  reconstruct->add_option("--json", rec.json_path, "write the report as JSON to FILE (- for stdout)");

  ScanSimOptions sim;
  auto* scan_sim = app.add_subcommand("scan-sim", "seeded simulated digitizer scan of a mesh");
  scan_sim->add_option("MESH", sim.mesh, "input mesh")->required();
  scan_sim->add_option("--out", sim.out, "output point cloud: .xyz or .ply")->required();
  scan_sim->add_option("--points", sim.points, "points in the scan, outliers included")->check(CLI::Range(10, 100000000))->capture_default_str();
  scan_sim->add_option("--noise-mm", sim.noise_mm, "Gaussian noise, standard deviation per axis [mm]")->check(CLI::Range(0.0, 100.0))->capture_default_str();
  scan_sim->add_option("--outliers", sim.outliers, "fraction of outlier points")->check(CLI::Range(0.0, 0.5))->capture_default_str();
  scan_sim->add_option("--holes", sim.holes, "missing patches")->check(CLI::Range(0, 1000))->capture_default_str();
  scan_sim->add_option("--hole-radius-mm", sim.hole_radius_mm, "radius of each missing patch [mm]")->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  scan_sim->add_flag("--no-normals", sim.no_normals, "write positions only");
  scan_sim->add_option("--seed", sim.seed, "random seed")->capture_default_str();
  scan_sim->add_option("--units", sim.units, "unit of the input mesh")->check(CLI::IsMember(unit_names()))->capture_default_str();
  scan_sim->add_option("--out-units", sim.out_units, "unit of the written scan")->check(CLI::IsMember(unit_names()))->capture_default_str();

  MetricsOptions met;
  auto* metrics = app.add_subcommand("metrics", "mesh quality, topology and distance to a reference");
  metrics->add_option("MESH", met.mesh, "mesh to measure")->required();
  metrics->add_option("--reference", met.reference, "reference mesh (distances both ways) or point cloud (points to mesh)");
  metrics->add_option("--samples", met.samples, "surface samples per mesh for mesh-to-mesh distance")->check(CLI::Range(100, 100000000))->capture_default_str();
  metrics->add_option("--seed", met.seed, "seed of the surface sampling")->capture_default_str();
  metrics->add_option("--units", met.units, "unit of MESH")->check(CLI::IsMember(unit_names()))->capture_default_str();
  metrics->add_option("--reference-units", met.reference_units, "unit of the reference (default: --units)")->check(CLI::IsMember(unit_names()));
  metrics->add_option("--json", met.json_path, "write the report as JSON to FILE (- for stdout)");

  ValidateOptions val;
  auto* validate = app.add_subcommand("validate", "check the physics engine against analytic solutions (mass-spring, restitution, incline, wrapping)");
  std::vector<std::string> scene_choices = sim::scene_names();
  scene_choices.push_back("all");
  validate->add_option("--scene", val.scene, "scene to run")->check(CLI::IsMember(scene_choices))->capture_default_str();
  validate->add_option("--set", val.sets, "override a scene key: key=value, or key=v1,v2 for a list key (repeatable; see --keys)");
  validate->add_flag("--keys", val.list_keys, "print the selected scenes' keys with defaults and meaning, and exit");
  validate->add_option("--json", val.json_path, "write the report as JSON to FILE (- for stdout); SVG plots go beside FILE");
  validate->add_option("--plots", val.plots_dir, "write the SVG plots into this folder (default: beside the JSON file)");

  SimulateOptions simo;
  auto* simulate = app.add_subcommand("simulate", "put a joint (spec YAML) through a protocol and record the motion");
  simulate->add_option("JOINT", simo.spec, "joint spec YAML (see docs/joint_spec.md)")->required();
  simulate->add_option("--protocol", simo.protocol, "settle, flexion-active, flexion-passive or laxity")
      ->check(CLI::IsMember({"settle", "flexion-active", "flexion-passive", "laxity"}))
      ->capture_default_str();
  simulate->add_option("--out", simo.out_dir, "recording folder (created; its parent must exist)")->required();
  simulate->add_option("--set", simo.sets, "override a spec key: dotted.key=value, list items by name (bones.humerus.contact_faces=1000); repeatable");
  simulate->add_option("--json", simo.json_path, "write a summary report as JSON to FILE (- for stdout)");

  AnalyzeOptions ana;
  auto* analyze = app.add_subcommand("analyze", "kinematics of a recording: joint angles, COR, ROM, laxity, moment arms");
  analyze->add_option("DIR", ana.dir, "recording folder written by arthro simulate")->required();
  analyze->add_option("--json", ana.json_path, "write the report as JSON to FILE (- for stdout)");
  analyze->add_option("--plots", ana.plots_dir, "write the SVG plots into this folder (default: beside the JSON file, else DIR)");
  analyze->add_flag("--no-plots", ana.no_plots, "write no plots");
  analyze->add_option("--cor-window-deg", ana.cor_window_deg, "flexion each window-fit and helical-axis COR window spans (the four-point method spans 30 deg)")
      ->check(CLI::Range(0.5, 90.0))
      ->capture_default_str();
  analyze->add_option("--smoothing-s", ana.smoothing_s, "moving-average window over the bone poses before measuring (0: raw)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();

  LaxityOptions lax;
  auto* laxity = app.add_subcommand("laxity", "valgus-varus deformation from three skin markers photographed before and after a load");
  laxity->add_option("BEFORE", lax.before, "photo before the load");
  laxity->add_option("AFTER", lax.after, "photo after the load");
  laxity->add_option("--markers", lax.markers, "'auto' (default), or marker points \"x,y;x,y;x,y\" given twice: for BEFORE, then AFTER (order: lateral epicondyle, medial epicondyle, styloid)");
  laxity->add_option("--marker-colour", lax.colour, "colour of the stickers")->check(CLI::IsMember({"green", "red", "blue", "bright"}))->capture_default_str();
  laxity->add_option("--hsv", lax.hsv, "custom sticker colour as an HSV box \"h,s,v:h,s,v\" (OpenCV scale: H 0-180, S and V 0-255)");
  laxity->add_option("--min-diameter-px", lax.min_diameter_px, "smallest marker diameter")->capture_default_str();
  laxity->add_option("--max-diameter-px", lax.max_diameter_px, "largest marker diameter")->capture_default_str();
  laxity->add_option("--lateral", lax.lateral, "side of the image the lateral epicondyle is on, forearm pointing down")->check(CLI::IsMember({"left", "right"}))->capture_default_str();
  laxity->add_option("--camera", lax.camera, "camera intrinsics (from camera-calibrate): marker centres are undistorted first");
  laxity->add_option("--session", lax.session, "CSV of flexion_deg (or voltage_V), before, after: a laxity-vs-flexion curve (SVG beside --json)");
  laxity->add_option("--goniometer", lax.goniometer, "goniometer calibration CSV (angle_deg, voltage_V) for a session given in volts");
  laxity->add_option("--annotate", lax.annotate_dir, "write annotated images (markers, triangle) into this folder");
  laxity->add_option("--csv", lax.csv_path, "write the results as CSV");
  laxity->add_option("--json", lax.json_path, "write the report as JSON to FILE (- for stdout)");

  CalibrateOptions cal;
  auto* calibrate = app.add_subcommand("camera-calibrate", "camera intrinsics and lens distortion from photos of a chessboard or ChArUco board");
  calibrate->add_option("IMAGES", cal.images, "photos of the board")->required();
  calibrate->add_option("--board", cal.board, "chessboard:COLSxROWS:SQUARE_MM (inner corners) or charuco:COLSxROWS:SQUARE_MM:MARKER_MM:DICT")->required();
  calibrate->add_option("--out", cal.out, "camera file (OpenCV YAML)")->required();
  calibrate->add_option("--json", cal.json_path, "write the report as JSON to FILE (- for stdout)");

  GoniometerOptions gon;
  auto* goniometer = app.add_subcommand("goniometer-fit", "least-squares flexion angle vs potentiometer voltage; converts voltage logs");
  goniometer->add_option("TABLE", gon.table, "CSV with columns angle_deg, voltage_V")->required();
  goniometer->add_option("--convert", gon.convert, "CSV log with a voltage_V column to convert to angles");
  goniometer->add_option("--out", gon.out, "where to write the converted log (default: stdout)");
  goniometer->add_option("--json", gon.json_path, "write the report as JSON to FILE (- for stdout)");

  RepairOptions rep;
  auto* repair = app.add_subcommand("repair", "any mesh (a polygon soup is fine) -> verified, printable closed solid, or exit 1 saying what remains");
  repair->add_option("IN", rep.in, "mesh: .stl .ply .obj .off .vtp (and assimp formats)")->required();
  repair->add_option("--out", rep.out, "printable part: .stl (binary) .3mf .obj .ply; written only when the part is printable")->required();
  repair->add_option("--json", rep.json_path, "write the report as JSON to FILE (- for stdout)");
  repair->add_option("--units", rep.units, "unit of IN's coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  repair->add_option("--out-units", rep.out_units, "unit of the written coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  repair->add_flag("--ascii", rep.ascii, "write ASCII STL instead of binary");
  repair->add_option("--merge-tolerance-mm", rep.merge_tolerance_mm, "merge vertices closer than this")->capture_default_str();
  repair->add_option("--min-component-fraction", rep.min_component_fraction, "drop components with fewer faces than this fraction of the largest")->capture_default_str();
  repair->add_option("--shape-tolerance", rep.shape_tolerance, "flag a repair changing volume or bounding box by more than this fraction")->capture_default_str();
  repair->add_flag("--no-fill-holes", rep.no_fill_holes, "leave holes open (the part then fails verification if it has any)");
  repair->add_flag("--no-union", rep.no_union, "do not join overlapping closed components by boolean union");
  repair->add_flag("--keep-self-intersections", rep.keep_self_intersections, "do not remove self-intersections (the part then fails verification if it has any)");
  add_profile_options(repair, rep.profile, "check against a process profile");

  auto* implant = app.add_subcommand("implant", "parametric implants: print a family's parameters, make a mesh from a parameter file");
  implant->require_subcommand(1);
  ImplantDefaultsOptions idef;
  auto* implant_defaults = implant->add_subcommand("defaults", "print a family's parameters (value, unit, lower and upper bound) as YAML");
  implant_defaults->add_option("--family", idef.family, "implant family")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  ImplantMakeOptions imake;
  auto* implant_make = implant->add_subcommand("make", "closed, manifold implant mesh from a parameter file, checked for printability");
  implant_make->add_option("PARAMS", imake.params, "parameter file (the shape `implant defaults` prints)")->required();
  implant_make->add_option("--out", imake.out, "implant mesh: .stl (binary) .3mf .obj .ply")->required();
  implant_make->add_option("--json", imake.json_path, "write the report as JSON to FILE (- for stdout)");
  implant_make->add_option("--edge-mm", imake.edge_mm, "target edge length of the mesh")->capture_default_str();
  implant_make->add_option("--out-units", imake.out_units, "unit of the written coordinates")->check(CLI::IsMember(unit_names()))->capture_default_str();
  implant_make->add_flag("--ascii", imake.ascii, "write ASCII STL instead of binary");
  add_profile_options(implant_make, imake.profile, "check against a process profile");
  implant_make->add_option("--max-overhang-deg", imake.max_overhang_deg,
                           "fail on downward surfaces flatter than this angle from the horizontal (unsupported overhangs; 0: no check)")->capture_default_str();
  implant_make->add_option("--build-direction", imake.build_direction, "the printer's up as X Y Z in the implant's frame")->expected(3)->capture_default_str();
  implant_make->add_option("--min-overhang-area-mm2", imake.min_overhang_area_mm2, "overhang regions smaller than this are reported, not failed")->capture_default_str();

  ImplantFitOptions ifit;
  auto* implant_fit = implant->add_subcommand("fit", "least-squares fit of a family to the native articular surface of the joint's proximal bone");
  implant_fit->add_option("JOINT", ifit.joint, "joint spec (YAML); the family is fitted to its proximal bone")->required();
  implant_fit->add_option("--out", ifit.out, "fitted parameter file (the shape `implant make` reads)")->required();
  implant_fit->add_option("--family", ifit.family, "implant family")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  implant_fit->add_option("--region-mm", ifit.region_mm, "bone vertices this close to the default implant's surface are fitted")->capture_default_str();
  implant_fit->add_option("--json", ifit.json_path, "write the report as JSON to FILE (- for stdout)");

  OptimizeOptions opt;
  auto* optimize_cmd = app.add_subcommand("optimize", "optimise implant parameters so the implanted joint's COR path and ROM match the native joint's");
  optimize_cmd->add_option("STUDY", opt.config, "study config (YAML; `arthro config defaults --study` prints every key)");
  optimize_cmd->add_option("--out", opt.out, "output folder: best.yaml, implant.stl, implanted_bone.stl, history.csv, plots, optimize.json; resumable");
  optimize_cmd->add_option("--json", opt.json_path, "also write the report as JSON to FILE (- for stdout)");
  RecoverOptions recover;
  auto* recover_cmd = optimize_cmd->add_subcommand("recover", "recovery test: a synthetic patient whose articular surface is the family member TRUTH, optimised from the defaults");
  recover_cmd->add_option("--truth", recover.truth, "parameter file of the synthetic patient's implant (`implant defaults` shape)")->required();
  recover_cmd->add_option("--out", recover.out, "output folder: recover.json, recovered.yaml, history.csv; resumable")->required();
  recover_cmd->add_option("--json", recover.json_path, "also write the report as JSON to FILE (- for stdout)");
  recover_cmd->add_option("--joint", recover.joint, "the joint whose bones the patient is built on")->capture_default_str();
  recover_cmd->add_option("--config", recover.config, "study config for the optimiser, cost and free parameters (its joint key is replaced by --joint)");
  recover_cmd->add_option("--max-evaluations", recover.max_evaluations, "override the optimiser's evaluation budget (0: the config's)")->capture_default_str();
  recover_cmd->add_option("--free", recover.free, "parameters to recover (default: the config's free list, else all)");

  SensitivityOptions sens;
  auto* sensitivity_cmd = app.add_subcommand("sensitivity", "sensitivity of the implanted joint's kinematics to the implant parameters (local, Morris, Sobol)");
  sensitivity_cmd->add_option("STUDY", sens.config, "study config (YAML; its sensitivity section)");
  sensitivity_cmd->add_option("--out", sens.out, "output folder: points/, shard_I_of_N.csv, sensitivity.csv/json; resumable");
  sensitivity_cmd->add_option("--shard", sens.shard, "evaluate slice i of N (i/N, 1-based; a job array's task) and write its shard file")->capture_default_str();
  sensitivity_cmd->add_option("--jobs", sens.jobs, "points evaluated in parallel (0: one per core)")->capture_default_str();
  sensitivity_cmd->add_option("--json", sens.json_path, "also write the report as JSON to FILE (- for stdout)");
  SensitivityMergeOptions merge;
  auto* merge_cmd = sensitivity_cmd->add_subcommand("merge", "combine the shard folders of one study and analyse them");
  merge_cmd->add_option("STUDY", merge.config, "the study config the shards were run with")->required();
  merge_cmd->add_option("SHARDS", merge.shards, "shard output folders")->required();
  merge_cmd->add_option("--out", merge.out, "output folder: sensitivity.csv, sensitivity.json")->required();
  merge_cmd->add_option("--json", merge.json_path, "also write the report as JSON to FILE (- for stdout)");

  auto* export_cmd = app.add_subcommand("export", "manufacturing output");
  export_cmd->require_subcommand(1);
  BatchOptions batch;
  auto* export_batch = export_cmd->add_subcommand("batch", "one repaired, validated part per row of a parameter table, with a manifest; resumable");
  export_batch->add_option("TABLE", batch.table, "CSV: header = parameter names with units (and an optional name column), one row per variant")->required();
  export_batch->add_option("--out", batch.out, "output folder (parts, manifest.csv, manifest.json, rows/)")->required();
  export_batch->add_option("--family", batch.family, "implant family of the table")->check(CLI::IsMember(mesh::implant::family_names()))->capture_default_str();
  export_batch->add_option("--jobs", batch.jobs, "variants made in parallel (0: one per core)")->capture_default_str();
  export_batch->add_option("--format", batch.format, "part format")->check(CLI::IsMember({"stl", "3mf", "obj", "ply"}))->capture_default_str();
  export_batch->add_option("--edge-mm", batch.edge_mm, "target edge length of the meshes")->capture_default_str();
  export_batch->add_option("--json", batch.json_path, "write a summary report as JSON to FILE (- for stdout)");
  add_profile_options(export_batch, batch.profile, "check every part against a process profile");

  auto* config = app.add_subcommand("config", "configuration files");
  config->require_subcommand(1);
  auto* defaults = config->add_subcommand("defaults", "print every reconstruct config key (or, with --study, every optimize/sensitivity study key) with its default, unit and meaning");
  bool study_defaults = false;
  defaults->add_flag("--study", study_defaults, "the study config of `optimize` and `sensitivity` instead");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  if (version) {
    std::printf("arthro %s\n", kVersion);
    return 0;
  }
  try {
    if (*reconstruct) return run_reconstruct(rec, g);
    if (*scan_sim) return run_scan_sim(sim, g);
    if (*metrics) return run_metrics(met, g);
    if (*validate) return run_validate(val, g.verbosity());
    if (*simulate) return run_simulate(simo, g.verbosity());
    if (*analyze) return run_analyze(ana, g.verbosity());
    if (*laxity) return run_laxity(lax, g.verbosity());
    if (*calibrate) return run_camera_calibrate(cal, g.verbosity());
    if (*goniometer) return run_goniometer_fit(gon, g.verbosity());
    if (*repair) return run_repair(rep, g.verbosity());
    if (*implant_defaults) return run_implant_defaults(idef);
    if (*implant_make) return run_implant_make(imake, g.verbosity());
    if (*export_batch) return run_export_batch(batch, g.verbosity());
    if (*implant_fit) return run_implant_fit(ifit, g.verbosity());
    if (*recover_cmd) return run_optimize_recover(recover, g.verbosity());
    if (*optimize_cmd) {
      if (opt.config.empty() || opt.out.empty()) throw InputError("optimize: give STUDY and --out (or the recover subcommand)");
      return run_optimize(opt, g.verbosity());
    }
    if (*merge_cmd) return run_sensitivity_merge(merge, g.verbosity());
    if (*sensitivity_cmd) {
      if (sens.config.empty() || sens.out.empty()) throw InputError("sensitivity: give STUDY and --out (or the merge subcommand)");
      return run_sensitivity(sens, g.verbosity());
    }
    if (*defaults && study_defaults) {
      std::fputs(study_defaults_yaml().c_str(), stdout);
      return 0;
    }
    if (*defaults) {
      std::fputs(config_defaults_yaml(mesh::ScanToSurfaceConfig{}).c_str(), stdout);
      return 0;
    }
    std::fputs(app.help().c_str(), stdout);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "arthro: error: %s\n", e.what());
    return 2;
  } catch (const ProcessError& e) {
    std::fprintf(stderr, "arthro: failed: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "arthro: failed: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "arthro: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace arthro::pipeline
