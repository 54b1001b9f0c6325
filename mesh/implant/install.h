#pragma once
// Installing an implant on a bone: the family frame placed in the bone's body frame, the bone
// resected (the family's resection solid removed) and the implant joined to what remains
// (CGAL corefinement, mesh/boolean.h).
#include <Eigen/Core>
#include <memory>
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
  bool in_region = false;      ///< installed by a RegionInstaller on the part of the bone inside its box
};

/// Resects `bone_B` with the family's resection solid and unites the implant with the rest.
/// The implanted bone comes in canonical order (mesh::canonical_order): corefinement numbers its
/// new vertices in an order that follows memory addresses, so without it two installs of the
/// same implant in one process could differ in their numbering.
/// ProcessError when the bone is not a closed solid or the booleans fail, naming `bone_name`.
Installation install(const TriMesh& bone_B, const std::string& bone_name, const Family& family, const std::vector<double>& values,
                     const Placement& placement, const MakeOptions& options = {});

/// An axis-aligned box in frame B.
struct Region {
  Eigen::Vector3d lo_B = Eigen::Vector3d::Zero(), hi_B = Eigen::Vector3d::Zero();
};

/// The box around the implant of these values and its resection solid, placed, `margin_m`
/// wider on every side: a RegionInstaller's region for installs near these values.
Region reach(const Family& family, const std::vector<double>& values, const Placement& placement, const MakeOptions& options, double margin_m);

/// A bone prepared for many installations in one region (the optimiser installs one implant per
/// evaluation). The bone is split once along the faces of an axis-aligned box: each install's
/// two booleans then run on the closed part inside the box (the bone's faces there, closed by
/// the box's), and the part outside, which no implant inside the box touches, is joined back
/// along the split. The implanted surface is the one install() gives; only the faces the box
/// crosses are cut along it. An implant or resection reaching within `clearance_m` of the box's
/// faces is installed on the whole bone by install() instead, so the result never depends on
/// which installs came before.
class RegionInstaller {
 public:
  /// ProcessError (naming `bone_name`) when the bone is not a closed solid or does not meet the
  /// box. When the split does not give two parts that meet edge to edge (a box face grazing the
  /// bone), every install runs on the whole bone; `region_problem()` says why.
  RegionInstaller(std::shared_ptr<const TriMesh> bone_B, std::string bone_name, const Eigen::Vector3d& lo_B, const Eigen::Vector3d& hi_B,
                  double clearance_m = 0.5e-3);

  Installation install(const Family& family, const std::vector<double>& values, const Placement& placement, const MakeOptions& options = {}) const;

  /// Empty when installs can run inside the box; otherwise why they all run on the whole bone.
  const std::string& region_problem() const { return problem_; }
  Eigen::Index inside_faces() const { return inside_.num_faces(); }  ///< faces of the part inside, its box faces included

 private:
  std::shared_ptr<const TriMesh> bone_;
  std::string name_;
  Eigen::Vector3d lo_, hi_;
  double clearance_ = 0.0;
  TriMesh inside_;               ///< bone inside the box, closed by the box's faces
  TriMesh outside_;              ///< bone outside the box, closed by the box's faces
  std::vector<bool> outside_box_;  ///< which of outside_'s faces are the box's
  double inside_volume_m3_ = 0.0;
  std::string problem_;
};

}  // namespace arthro::mesh::implant
