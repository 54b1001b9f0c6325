#pragma once
// `arthro repair`: any mesh (a polygon soup is fine) → a verified printable solid, each step
// counted, or a report of what remains.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>

#include "common/progress.h"
#include "common/tri_mesh.h"
#include "export/printability.h"
#include "mesh/repair.h"

namespace arthro::exporter {

struct PrintRepairConfig {
  /// Vertices closer than this merge [m]: gaps a CAD export or an STL round trip leaves.
  double merge_tolerance_m = 1e-6;
  /// Components with fewer faces than this fraction of the largest one are dropped (counted).
  double min_component_fraction = 0.01;
  bool fill_holes = true;
  bool remove_self_intersections = true;
  /// Overlapping closed components (intersecting shells) are joined by a boolean union.
  bool unite_overlapping_components = true;
  /// Components enclosing no volume after hole filling (stray facets) are removed (counted),
  /// except the largest.
  bool remove_debris = true;
  /// A repair changing the volume by more than this fraction, or moving a bounding-box face by
  /// more than this fraction of the box diagonal, is flagged `shape_changed`.
  double shape_tolerance_rel = 0.01;
};

struct PrintRepairReport {
  std::int64_t input_faces = 0, input_vertices = 0;
  mesh::Topology input_topology;
  /// Volume of the input when it is a closed oriented manifold (otherwise it has none and
  /// `input_closed` is false).
  bool input_closed = false;
  double input_volume_m3 = 0;
  Eigen::Vector3d input_bbox_min_m = Eigen::Vector3d::Zero(), input_bbox_max_m = Eigen::Vector3d::Zero();
  std::map<std::string, std::int64_t> fixes;  ///< mesh::RepairResult::fixes
  TriMesh mesh;                               ///< the repaired mesh
  PrintCheck check;                           ///< of the repaired mesh
  /// (after - before) / before, when the input was closed (NaN otherwise).
  double volume_change_rel = 0;
  double bbox_change_m = 0;                   ///< largest move of a bounding-box face
  bool shape_changed = false;
  bool printable() const { return check.printable(); }
};

/// Repairs `mesh` [m] and checks the result (against `profile` when given). Never throws for a
/// mesh it cannot make printable: the report says what remains. Deterministic.
PrintRepairReport repair_for_print(TriMesh mesh, const PrintRepairConfig& config, const ProcessProfile* profile, Progress& progress);

}  // namespace arthro::exporter
