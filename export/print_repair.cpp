#include "export/print_repair.h"

#include <cmath>

namespace arthro::exporter {

namespace {

void bounding_box(const TriMesh& m, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  lo.setZero();
  hi.setZero();
  if (m.num_vertices() == 0) return;
  lo = m.V.colwise().minCoeff().transpose();
  hi = m.V.colwise().maxCoeff().transpose();
}

}  // namespace

PrintRepairReport repair_for_print(TriMesh input, const PrintRepairConfig& config, const ProcessProfile* profile, Progress& progress) {
  PrintRepairReport report;
  report.input_faces = input.num_faces();
  report.input_vertices = input.num_vertices();
  report.input_topology = mesh::topology(input);
  report.input_closed = report.input_topology.closed_manifold();
  report.input_volume_m3 = report.input_closed ? mesh::signed_volume(input) : 0.0;
  bounding_box(input, report.input_bbox_min_m, report.input_bbox_max_m);

  mesh::RepairConfig rc;
  rc.merge_tolerance_m = config.merge_tolerance_m;
  rc.remove_duplicate_faces = true;
  rc.stitch_borders = true;
  rc.keep_largest_component = false;
  rc.min_component_fraction = config.min_component_fraction;
  rc.fill_holes = config.fill_holes;
  rc.remove_self_intersections = config.remove_self_intersections;
  rc.unite_overlapping_components = config.unite_overlapping_components;
  rc.remove_debris = config.remove_debris;
  mesh::RepairResult repaired = mesh::repair_mesh(std::move(input), rc, progress);
  // The repair counted the self-intersections on the final geometry (orienting changes none).
  const std::int64_t self_intersections = repaired.self_intersections_left;
  report.fixes = std::move(repaired.fixes);
  report.mesh = std::move(repaired.mesh);

  {
    auto step = progress.step("verify");
    report.check = check_printable(report.mesh, profile, 20, self_intersections);
    report.check.split_vertices = report.fixes["non_manifold_vertices_split"];
  }
  const double before = std::abs(report.input_volume_m3);
  report.volume_change_rel = report.input_closed && before > 0 ? (report.check.volume_m3 - before) / before : std::nan("");
  Eigen::Vector3d lo, hi;
  bounding_box(report.mesh, lo, hi);
  report.bbox_change_m = std::max((lo - report.input_bbox_min_m).cwiseAbs().maxCoeff(), (hi - report.input_bbox_max_m).cwiseAbs().maxCoeff());
  const double diagonal = (report.input_bbox_max_m - report.input_bbox_min_m).norm();
  report.shape_changed = (std::isfinite(report.volume_change_rel) && std::abs(report.volume_change_rel) > config.shape_tolerance_rel) || report.bbox_change_m > config.shape_tolerance_rel * diagonal;
  return report;
}

}  // namespace arthro::exporter
