#pragma once
// Is a mesh a printable solid, and does it respect a process profile?
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/tri_mesh.h"
#include "export/process_profile.h"
#include "mesh/topology.h"

namespace arthro::exporter {

/// A place where a part breaks a profile limit.
struct ProfileViolation {
  std::string kind;        ///< "feature" (thinner than min_feature), "wall" (than min_wall), "layer"
  double value_m = 0;      ///< the thinnest thickness there [m]
  double limit_m = 0;      ///< the limit it breaks [m]
  std::int64_t faces = 0;  ///< faces of the region
  double area_m2 = 0;      ///< area of the region
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();  ///< where its thinnest face is [m]
};

struct PrintCheck {
  std::int64_t faces = 0, vertices = 0;
  mesh::Topology topology;
  std::int64_t self_intersections = 0;      ///< intersecting face pairs (not neighbours)
  std::int64_t components_without_volume = 0;  ///< closed components enclosing (almost) nothing
  double volume_m3 = 0, area_m2 = 0;
  Eigen::Vector3d bbox_min_m = Eigen::Vector3d::Zero(), bbox_max_m = Eigen::Vector3d::Zero();

  bool profile_checked = false;
  std::string profile;
  double min_thickness_m = 0;                ///< thinnest wall (profile checks only)
  std::vector<ProfileViolation> violations;  ///< thinnest first

  /// Closed oriented 2-manifold, no self-intersections, positive volume, no empty shells.
  bool solid() const {
    return faces > 0 && topology.closed_manifold() && self_intersections == 0 && volume_m3 > 0 && components_without_volume == 0;
  }
  /// What keeps it from being a solid, in words ("" when it is one).
  std::string problems() const;
  /// Vertices the repair split at non-manifold edges and vertices (set by repair_for_print):
  /// explains self-intersections that are bodies touching where they used to share an edge.
  std::int64_t split_vertices = 0;
  bool printable() const { return solid() && violations.empty(); }
};

/// Checks `mesh` [m]; with a profile also its wall thickness (on the +z build direction for the
/// layer check). At most `max_violations` regions of each kind are listed.
/// `known_self_intersections` ≥ 0 is used instead of testing again (a repair that just counted
/// them on this geometry).
PrintCheck check_printable(const TriMesh& mesh, const ProcessProfile* profile = nullptr, int max_violations = 20,
                           std::int64_t known_self_intersections = -1);

}  // namespace arthro::exporter
