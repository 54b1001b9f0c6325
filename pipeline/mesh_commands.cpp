#include "pipeline/mesh_commands.h"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/file_name.h"
#include "common/version.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/point_cloud_io.h"
#include "mesh/scan_sim.h"
#include "mesh/scan_to_surface.h"
#include "pipeline/config.h"
#include "pipeline/internal/report_json.h"
#include "pipeline/report.h"

namespace arthro::pipeline {

namespace {

using nlohmann::json;

constexpr double kMm = 1e3;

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

// A mesh in the unit named by --units, with a warning when its size suggests another unit.
TriMesh read_mesh_warning_on_units(const std::string& file, const std::string& units, Progress& progress) {
  const LengthUnit unit = parse_length_unit(units, "--units");
  TriMesh mesh = mesh::read_mesh(file, unit);
  mesh::warn_if_unit_looks_wrong(mesh.V, unit, file, progress);
  return mesh;
}

}  // namespace

// --- reconstruct ------------------------------------------------------------------------


int run_reconstruct(const ReconstructOptions& o, Verbosity verbosity) {
  mesh::ScanToSurfaceConfig config;
  if (!o.config.empty()) load_config(o.config, config);
  if (o.target_faces >= 0) config.decimate.target_faces = o.target_faces;
  if (!o.method.empty()) config.reconstruct.method = o.method == "poisson" ? mesh::ReconstructionMethod::poisson : mesh::ReconstructionMethod::advancing_front;
  check_output(o.out, o.scan);
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.scan);
  const std::string ext = lower_extension(o.out);
  if (ext != "stl" && ext != "ply" && ext != "obj" && ext != "off") throw InputError(o.out, "", "output must be .stl, .ply, .obj or .off");

  ProgressDisplay display(verbosity);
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
  if (verbosity != Verbosity::quiet) print_summary(result.metrics, o.out);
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

int run_scan_sim(const ScanSimOptions& o, Verbosity verbosity) {
  check_output(o.out, o.mesh);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const TriMesh mesh = read_mesh_warning_on_units(o.mesh, o.units, progress);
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
  if (verbosity != Verbosity::quiet)
    std::fprintf(stderr, "%s: %lld points (%s normals)\n", o.out.c_str(), static_cast<long long>(scan.size()), scan.has_normals() ? "with" : "without");
  return 0;
}

// --- metrics ----------------------------------------------------------------------------

int run_metrics(const MetricsOptions& o, Verbosity verbosity) {
  if (!o.json_path.empty() && o.json_path != "-") check_output(o.json_path, o.mesh);
  ProgressDisplay display(verbosity);
  Progress progress(display.observer());
  const TriMesh mesh = read_mesh_warning_on_units(o.mesh, o.units, progress);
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
  if (o.json_path != "-" && verbosity != Verbosity::quiet) {
    print_summary(metrics, o.mesh);
    if (report.contains("distance_to_reference_mm")) {
      const auto& d = report["distance_to_reference_mm"];
      std::fprintf(stderr, "distance to %s: mean %.4f mm, p99 %.4f mm, max %.4f mm\n", o.reference.c_str(), d["mean"].get<double>(), d["p99"].get<double>(),
                   d["max"].get<double>());
    }
  }
  return 0;
}

}  // namespace arthro::pipeline
