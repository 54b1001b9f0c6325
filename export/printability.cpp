#include "export/printability.h"

#include <cmath>

#include "mesh/metrics.h"
#include "mesh/thickness.h"

namespace arthro::exporter {

std::string PrintCheck::problems() const {
  std::string s;
  const auto add = [&](const std::string& text) { s += (s.empty() ? "" : "; ") + text; };
  if (faces == 0) add("no faces");
  if (topology.boundary_edges > 0) add(std::to_string(topology.boundary_edges) + " open (boundary) edges");
  if (topology.non_manifold_edges > 0) add(std::to_string(topology.non_manifold_edges) + " non-manifold edges");
  if (topology.non_manifold_vertices > 0) add(std::to_string(topology.non_manifold_vertices) + " non-manifold vertices");
  if (topology.inconsistent_edges > 0) add(std::to_string(topology.inconsistent_edges) + " edges between faces of opposite orientation");
  if (topology.degenerate_faces > 0) add(std::to_string(topology.degenerate_faces) + " degenerate faces");
  if (self_intersections > 0) {
    add(std::to_string(self_intersections) + " self-intersecting face pairs" +
        (split_vertices > 0 ? " (bodies that met at non-manifold edges or vertices touch there once split: separate or merge them in the source model)" : ""));
  }
  if (components_without_volume > 0) add(std::to_string(components_without_volume) + " components enclosing no volume (flat or two-sided sheets)");
  if (faces > 0 && !(volume_m3 > 0)) add("volume " + std::to_string(volume_m3 * 1e9) + " mm^3 is not positive");
  return s;
}

PrintCheck check_printable(const TriMesh& mesh, const ProcessProfile* profile, int max_violations, std::int64_t known_self_intersections) {
  PrintCheck check;
  const mesh::MeshMetrics metrics = mesh::mesh_metrics(mesh, known_self_intersections < 0);
  check.faces = metrics.faces;
  check.vertices = metrics.vertices;
  check.topology = metrics.topology;
  check.self_intersections = known_self_intersections < 0 ? metrics.self_intersections : known_self_intersections;
  check.volume_m3 = metrics.volume_m3;
  check.area_m2 = metrics.area_m2;
  check.bbox_min_m = metrics.bbox_min_m;
  check.bbox_max_m = metrics.bbox_max_m;

  // A shell encloses nothing when its volume is negligible against its area times the extent.
  int count = 0;
  const std::vector<int> component = mesh::face_components(mesh, &count);
  std::vector<double> volume(static_cast<std::size_t>(count), 0.0), area(static_cast<std::size_t>(count), 0.0);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const auto k = static_cast<std::size_t>(component[static_cast<std::size_t>(f)]);
    volume[k] += a.dot(b.cross(c)) / 6.0;
    area[k] += 0.5 * (b - a).cross(c - a).norm();
  }
  for (std::size_t k = 0; k < volume.size(); ++k)
    if (std::abs(volume[k]) <= 1e-9 * std::pow(area[k], 1.5)) ++check.components_without_volume;

  if (profile != nullptr) {
    check.profile_checked = true;
    check.profile = profile->name;
    const mesh::WallThickness t = mesh::wall_thickness(mesh);
    check.min_thickness_m = t.min_m;
    const auto add_regions = [&](const std::vector<mesh::ThinRegion>& regions, const char* kind, double limit, double lower) {
      int listed = 0;
      for (const mesh::ThinRegion& r : regions) {
        if (r.min_thickness_m < lower) continue;  // already listed as the stricter kind
        if (listed++ == max_violations) break;
        check.violations.push_back({kind, r.min_thickness_m, limit, r.faces, r.area_m2, r.p_thinnest_m});
      }
    };
    add_regions(mesh::thin_regions(mesh, t, profile->min_feature_m), "feature", profile->min_feature_m, 0.0);
    add_regions(mesh::thin_regions(mesh, t, profile->min_wall_m), "wall", profile->min_wall_m, profile->min_feature_m);
    const double height = metrics.bbox_max_m.z() - metrics.bbox_min_m.z();
    if (mesh.num_faces() > 0 && height < 2 * profile->layer_m)
      check.violations.push_back({"layer", height, 2 * profile->layer_m, mesh.num_faces(), metrics.area_m2, metrics.bbox_min_m});
  }
  return check;
}

}  // namespace arthro::exporter
