// sim/internal/node_field_contact.h: a tissue node's contact with a bone's signed-distance field.
#include "sim/internal/node_field_contact.h"

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btCompoundCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>

#include <algorithm>
#include <new>

namespace arthro::sim::internal {

namespace {

Eigen::Vector3d eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btVector3 bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

class NodeFieldAlgorithm final : public btActivatingCollisionAlgorithm {
 public:
  NodeFieldAlgorithm(const btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* w0,
                     const btCollisionObjectWrapper* w1, bool bone_first, const NodeSurface& surface)
      : btActivatingCollisionAlgorithm(ci, w0, w1), bone_first_(bone_first), surface_(&surface) {}

  ~NodeFieldAlgorithm() override { release(); }

  void processCollision(const btCollisionObjectWrapper* w0, const btCollisionObjectWrapper* w1, const btDispatcherInfo&,
                        btManifoldResult* result) override {
    const btCollisionObjectWrapper* node = bone_first_ ? w1 : w0;
    const btCollisionObjectWrapper* bone = bone_first_ ? w0 : w1;
    const double units = surface_->units_per_m;
    const double radius = static_cast<const btSphereShape*>(node->getCollisionShape())->getRadius();
    // As in sim/internal/shell_collision.cpp: the larger shape's threshold bounds the
    // manifold's before one exists.
    const double threshold = std::max(node->getCollisionShape()->getContactBreakingThreshold(gContactBreakingThreshold),
                                      bone->getCollisionShape()->getContactBreakingThreshold(gContactBreakingThreshold)) +
                             result->m_closestPointDistanceThreshold;
    const double level_m = (radius + threshold) / units + 1e-6;
    const btTransform& X_WO = bone->getWorldTransform();
    const btVector3 c_W = node->getWorldTransform().getOrigin();
    const Eigen::Vector3d p_B = surface_->X_BO * (eig(X_WO.invXform(c_W)) / units);
    const DistanceField& field = *surface_->field;
    if (field.far_above(p_B, level_m)) return release();
    const DistanceField::Sample f = field.at(p_B, level_m);
    const double g = f.gradient.norm();
    if (!(f.value < level_m) || !(g > 0)) return release();
    const btVector3 n_W = X_WO.getBasis() * bt(surface_->X_BO.linear().transpose() * (f.gradient / g));
    const double value = f.value * units;
    if (!manifold_) manifold_ = m_dispatcher->getNewManifold(node->getCollisionObject(), bone->getCollisionObject());
    result->setPersistentManifold(manifold_);
    result->refreshContactPoints();
    // In the manifold's order (the node its body 0): the normal on the bone towards the node and
    // the point on the bone's surface.
    result->addContactPoint(n_W, c_W - n_W * value, value - radius);
    result->refreshContactPoints();
    result->setPersistentManifold(nullptr);
  }

  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return 1;  // no continuous collision detection in these worlds
  }

  void getAllContactManifolds(btManifoldArray& manifolds) override {
    if (manifold_) manifolds.push_back(manifold_);
  }

 private:
  void release() {
    if (!manifold_) return;
    m_dispatcher->releaseManifold(manifold_);
    manifold_ = nullptr;
  }

  bool bone_first_;
  const NodeSurface* surface_;
  btPersistentManifold* manifold_ = nullptr;
};

static_assert(sizeof(NodeFieldAlgorithm) <= sizeof(btCompoundCollisionAlgorithm));

}  // namespace

struct NodeFieldContact::CreateFunc final : btCollisionAlgorithmCreateFunc {
  CreateFunc(btCollisionAlgorithmCreateFunc* fallback, bool bone_first) : fallback(fallback) { m_swapped = bone_first; }

  btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* w0,
                                                 const btCollisionObjectWrapper* w1) override {
    const btCollisionObjectWrapper* node = m_swapped ? w1 : w0;
    const btCollisionObjectWrapper* bone = m_swapped ? w0 : w1;
    const auto* surface = static_cast<const NodeSurface*>(bone->getCollisionObject()->getUserPointer());
    if (!surface || node->getCollisionObject()->getUserIndex() != 0) return fallback->CreateCollisionAlgorithm(ci, w0, w1);
    void* memory = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(NodeFieldAlgorithm));
    return new (memory) NodeFieldAlgorithm(ci, w0, w1, m_swapped, *surface);
  }

  btCollisionAlgorithmCreateFunc* fallback;
};

NodeFieldContact::NodeFieldContact(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config) {
  const int bones[2] = {COMPOUND_SHAPE_PROXYTYPE, TRIANGLE_MESH_SHAPE_PROXYTYPE};
  for (int k = 0; k < 2; ++k) {
    funcs_[2 * k] = std::make_unique<CreateFunc>(config.getCollisionAlgorithmCreateFunc(SPHERE_SHAPE_PROXYTYPE, bones[k]), false);
    funcs_[2 * k + 1] = std::make_unique<CreateFunc>(config.getCollisionAlgorithmCreateFunc(bones[k], SPHERE_SHAPE_PROXYTYPE), true);
    dispatcher.registerCollisionCreateFunc(SPHERE_SHAPE_PROXYTYPE, bones[k], funcs_[2 * k].get());
    dispatcher.registerCollisionCreateFunc(bones[k], SPHERE_SHAPE_PROXYTYPE, funcs_[2 * k + 1].get());
  }
}

NodeFieldContact::~NodeFieldContact() = default;

}  // namespace arthro::sim::internal
