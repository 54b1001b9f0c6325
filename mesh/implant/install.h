#pragma once
// Installing an implant on a bone: the family frame placed in the bone's body frame, the bone
// resected (the family's resection solid removed) and the implant joined to what remains
// (CGAL corefinement, mesh/boolean.h).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "common/tri_mesh.h"
#include "mesh/implant/family.h"

namespace arthro::mesh::implant {

/// The family frame I in the bone's body frame B: p_B = A_BI p_I + p_BI. A_BI is orthonormal;
/// its determinant is -1 when the family frame is mirrored onto the bone (the families are
/// described for a left limb, so a right limb's implant is their mirror image).
struct Placement {
  Eigen::Matrix3d A_BI = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_BI = Eigen::Vector3d::Zero();
  Eigen::Vector3d to_bone(const Eigen::Vector3d& p_I) const { return A_BI * p_I + p_BI; }
  Eigen::Vector3d to_family(const Eigen::Vector3d& p_B) const { return A_BI.transpose() * (p_B - p_BI); }
  bool mirrored() const { return A_BI.determinant() < 0; }
};

/// The frame with origin `origin_B` and axes x, y, z along `x_B`, `y_B` (made orthogonal to x)
/// and `z_B` (made orthogonal to both; its sign chooses mirrored or not). InputError when the
/// directions are not finite or nearly parallel.
Placement placement_from_axes(const Eigen::Vector3d& origin_B, const Eigen::Vector3d& x_B, const Eigen::Vector3d& y_B,
                              const Eigen::Vector3d& z_B);

/// The mesh in frame I moved to frame B (faces reversed when the placement mirrors, so the
/// mesh stays outward oriented).
TriMesh place(const TriMesh& mesh_I, const Placement& placement);

struct Installation {
  TriMesh bone;                ///< implanted bone, frame B: closed, outward oriented, in canonical order
  TriMesh implant;             ///< the implant, frame B
  double resected_volume_m3 = 0.0;  ///< bone removed
  double implant_volume_m3 = 0.0;
};

/// Resects `bone_B` with the family's resection solid and unites the implant with the rest.
/// The implanted bone comes in canonical order (mesh::canonical_order): corefinement numbers its
/// new vertices in an order that follows memory addresses, so without it two installs of the
/// same implant in one process could differ in their numbering.
/// ProcessError when the bone is not a closed solid or the booleans fail, naming `bone_name`.
Installation install(const TriMesh& bone_B, const std::string& bone_name, const Family& family, const std::vector<double>& values,
                     const Placement& placement, const MakeOptions& options = {});

}  // namespace arthro::mesh::implant
