#pragma once
// Contacts of a tissue node (a sphere) with a bone's smooth signed-distance field
// (sim/distance_field.h) instead of the bone's collision shape. With `solver.contact:
// elastic_foundation` the bones meet through their fields; their chains' nodes then meet them
// there too, at the same surface the equilibrium model's nodes press on, rather than at a moving
// bone's sphere shell (up to a sphere's radius further out, and bumpy between its spheres). The
// node keeps Bullet's own contact: one point per node and bone, from the field's value and
// gradient at the node's centre (the point on the bone is the centre less the value along the
// unit gradient, the depth the value less the node's radius), solved by Bullet as its own.
//
// Internal to sim/internal (Bullet's headers).
#include <btBulletCollisionCommon.h>

#include <Eigen/Geometry>
#include <memory>

#include "sim/distance_field.h"

namespace arthro::sim::internal {

/// A bone's surface for tissue nodes, set as its collision object's user pointer: the field (its
/// body frame B, metres), the collision object's frame O in B, and Bullet's length units per
/// metre.
struct NodeSurface {
  std::shared_ptr<const DistanceField> field;
  Eigen::Isometry3d X_BO = Eigen::Isometry3d::Identity();
  double units_per_m = 1.0;
};

/// Registers the node-against-field contact on `dispatcher` for a sphere against a compound or a
/// triangle mesh, both orders. A pair is a node's when one object is a sphere with user index 0
/// (the tissue nodes') and the other carries a NodeSurface; every other pair goes to `config`'s
/// own algorithm. Must outlive every collision algorithm the dispatcher makes.
class NodeFieldContact {
 public:
  NodeFieldContact(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config);
  ~NodeFieldContact();
  NodeFieldContact(const NodeFieldContact&) = delete;
  NodeFieldContact& operator=(const NodeFieldContact&) = delete;

 private:
  struct CreateFunc;
  std::unique_ptr<CreateFunc> funcs_[4];
};

}  // namespace arthro::sim::internal
