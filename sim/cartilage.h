#pragma once
// Articular cartilage shaped to the bone it meets. A bone's contact mesh stands for its
// subchondral bone, and the cartilage on it is a layer of the bone's cartilage_m. Shaping
// replaces that constant layer, over the articular region, by the thickness that makes the
// cartilage surface congruent with the partner's over an arc of flexion: at each vertex, the
// partner's surface is measured from every pose of the arc, and where it stays at nearly one
// distance (the trochlea turning under the trochlear notch, the capitellum under the radial
// head's dish) the layer fills the gap to `clearance_m` at the closest approach. Where the
// partner's distance varies over the arc (a fossa the olecranon swings into) or is beyond the
// thickest layer allowed (and the bone is not to be built up that far: fill_bone_m), the bone
// keeps its constant layer: shaping never brings a surface to one that only meets it at the end
// of the arc, so it does not set the range of motion.
//
// The arc turns the forearm about a flexion axis: the proximal frame's Z through the joint
// centre, or (fit_axis) the axis about which the partner's surface best turns under the shaped
// bones: the one that makes the distances at their vertices vary least over the arc.
//
// Both joint models read the cartilage surface from the contact mesh (its vertices at the
// subchondral bone plus cartilage_m along the normal), so the shaped layer is applied by moving
// each vertex along its normal by the shaped thickness minus cartilage_m. The elastic
// foundation's stiffness stays that of cartilage_m (a thicker layer is softer; the difference is
// the ratio of the thicknesses, at most max_m / cartilage_m).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "common/tri_mesh.h"
#include "mesh/signed_distance.h"
#include "sim/joint.h"

namespace arthro::sim {

/// A bone the cartilage is shaped against: its signed distance (its own body frame), its
/// cartilage layer and pose, and whether the arc turns the shaped bone against it (a fixed
/// bone) or the two flex together (another forearm bone).
struct CartilagePartner {
  const mesh::SignedDistance* distance = nullptr;
  double layer_m = 0.0;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  bool turns = true;
};

/// A moving bone whose cartilage is shaped: its contact mesh (body frame [m]) and pose, its
/// settings, and the bones it meets.
struct ShapedBone {
  const TriMesh* contact = nullptr;
  const ContactRegion* region = nullptr;
  double nominal_m = 0.0;  ///< its constant layer (cartilage_m)
  ConformingCartilage settings;
  std::string where;       ///< bones.NAME.conforming_cartilage, for errors
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  std::vector<CartilagePartner> partners;
  /// The arc's poses as rotations [rad] about the flexion axis from the bone's pose.
  std::vector<double> turns_rad;
};

/// The arc's turns for settings whose flexion the bone is at now (flexion0 [rad]). InputError
/// for settings out of range (naming `where`'s keys).
std::vector<double> arc_turns(const ConformingCartilage& settings, double flexion0_rad, const std::string& where);

/// The axis (world frame) that makes the partners' distances at the shaped bones' vertices vary
/// least over their arcs, from `start` (the proximal frame's axis): a pattern search over the
/// axis' direction and position.
CartilageAxis fit_flexion_axis(const std::vector<ShapedBone>& bones, const FlexionAxis& start);

/// A given axis (the articular surface's or the spec's: `source` says which) with how much the
/// partners' distances vary over the arcs about it and about the proximal frame's axis `frame`,
/// measured as fit_flexion_axis measures its start and its result (the same points and poses).
CartilageAxis axis_spread(const std::vector<ShapedBone>& bones, const FlexionAxis& axis, const FlexionAxis& frame, CartilageAxis::Source source);

/// The bone's contact mesh with its articular vertices moved along their normals by the shaped
/// thickness minus its constant layer, and in `report` what was done.
TriMesh conform_cartilage(const ShapedBone& bone, const FlexionAxis& axis, CartilageReport& report);

/// The cartilage surface a contact mesh stands for: each vertex moved out along its normal by
/// the bone's constant layer (the shaped thickness is already in the mesh). For viewing.
TriMesh cartilage_surface(const TriMesh& contact_B, double layer_m);

}  // namespace arthro::sim
