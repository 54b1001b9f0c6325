// sim/internal/shell_collision.h: a sphere shell's contacts with a fixed mesh, tested only for the
// spheres within reach.
#include "sim/internal/shell_collision.h"

#include <BulletCollision/CollisionDispatch/btActivatingCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/CollisionDispatch/btCompoundCollisionAlgorithm.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/CollisionShapes/btConcaveShape.h>
#include <BulletCollision/CollisionShapes/btTriangleCallback.h>

#include <cmath>
#include <limits>
#include <new>

#include "common/nearest_on_triangle.h"

namespace arthro::sim::internal {

namespace {

// A sphere measured within reach (or within this fraction of its radius beyond it) is tested
// every step until it has moved that far relative to the mesh, and then measured again.
constexpr double kRecheckFraction = 0.25;

Eigen::Vector3d eig(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btVector3 bt(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// The faces of a mesh within `reach` of a sphere's centre c (mesh frame, Bullet units): each
// face's point nearest c, and its normal for a centre on the face itself.
struct NearFaces final : btTriangleCallback {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double reach = 0;
  struct Hit {
    Eigen::Vector3d q, n;  // nearest point; unit direction from it to the centre
    double distance;
  };
  std::vector<Hit> hits;

  void processTriangle(btVector3* t, int, int) override {
    const Eigen::Vector3d a = eig(t[0]), b = eig(t[1]), d = eig(t[2]);
    const Eigen::Vector3d q = nearest_on_triangle(a, b, d, c);
    if (!q.allFinite()) return;  // a degenerate face: its neighbours carry the contact
    const double distance = (c - q).norm();
    if (distance >= reach) return;
    Eigen::Vector3d n = c - q;
    if (distance > 1e-12 * reach) n /= distance;
    else n = (b - a).cross(d - a).normalized();  // the centre on the face: its outward normal
    if (n.allFinite()) hits.push_back({q, n, distance});
  }
};

class ShellMeshAlgorithm final : public btActivatingCollisionAlgorithm {
 public:
  ShellMeshAlgorithm(const btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* w0,
                     const btCollisionObjectWrapper* w1, bool mesh_first, const ShellSpheres& shell, const MeshDistance& mesh)
      : btActivatingCollisionAlgorithm(ci, w0, w1), mesh_first_(mesh_first), shell_(&shell), mesh_(&mesh), spheres_(shell.X_OS.size()) {}

  ~ShellMeshAlgorithm() override {
    for (Sphere& s : spheres_) release(s);
  }

  void processCollision(const btCollisionObjectWrapper* w0, const btCollisionObjectWrapper* w1, const btDispatcherInfo&,
                        btManifoldResult* result) override {
    const btCollisionObjectWrapper* shell = mesh_first_ ? w1 : w0;
    const btCollisionObjectWrapper* mesh = mesh_first_ ? w0 : w1;
    const auto* mesh_shape = static_cast<const btConcaveShape*>(mesh->getCollisionShape());
    const bool shell_is_body0 = result->getBody0Internal() == shell->getCollisionObject();
    const double units = mesh_->units_per_m;
    const double radius = shell_->sphere->getRadius();
    // A point is kept within the manifold's breaking threshold; the manifold takes the smaller
    // of the two shapes' thresholds, so the larger bounds it before a manifold exists.
    const double threshold = std::max(shell->getCollisionShape()->getContactBreakingThreshold(gContactBreakingThreshold),
                                      mesh->getCollisionShape()->getContactBreakingThreshold(gContactBreakingThreshold)) +
                             result->m_closestPointDistanceThreshold;
    const double reach_m = (radius + threshold) / units + 1e-6;
    const double band_m = kRecheckFraction * radius / units;
    const btTransform& X_WM = mesh->getWorldTransform();
    const btTransform X_MO = X_WM.inverse() * shell->getWorldTransform();
    for (std::size_t i = 0; i < spheres_.size(); ++i) {
      Sphere& s = spheres_[i];
      const btVector3 c = X_MO * shell_->X_OS[i].getOrigin();
      const Eigen::Vector3d p_M = eig(c) / units;
      if (!s.measured || (p_M - s.p_M).norm() >= s.slack_m) {
        const double d = (mesh_->distance->nearest(p_M).point - p_M).norm();
        s.measured = true;
        s.p_M = p_M;
        s.within_reach = d <= reach_m + band_m;
        s.slack_m = s.within_reach ? band_m : d - reach_m;
      }
      if (!s.within_reach) {
        release(s);
        continue;
      }
      if (!s.manifold) s.manifold = m_dispatcher->getNewManifold(shell->getCollisionObject(), mesh->getCollisionObject());
      result->setPersistentManifold(s.manifold);
      // The points the motion has taken apart (or along the surface) go before this step's are
      // added, so that they do not take the manifold's four places from them.
      result->refreshContactPoints();
      if (shell_is_body0) result->setShapeIdentifiersA(-1, static_cast<int>(i));
      else result->setShapeIdentifiersB(-1, static_cast<int>(i));
      faces_.c = eig(c);
      faces_.reach = radius + s.manifold->getContactBreakingThreshold() + result->m_closestPointDistanceThreshold;
      faces_.hits.clear();
      const btVector3 extent(faces_.reach, faces_.reach, faces_.reach);
      mesh_shape->processAllTriangles(&faces_, c - extent, c + extent);
      for (const NearFaces::Hit& h : faces_.hits) {
        const btVector3 n_W = X_WM.getBasis() * bt(h.n);
        const double depth = h.distance - radius;
        // In the manifold's order (the shell its body 0, whichever the pair's is): the normal on
        // the mesh towards the sphere and the point on the mesh.
        result->addContactPoint(n_W, X_WM * bt(h.q), depth);
      }
      result->refreshContactPoints();
      result->setPersistentManifold(nullptr);
    }
  }

  btScalar calculateTimeOfImpact(btCollisionObject*, btCollisionObject*, const btDispatcherInfo&, btManifoldResult*) override {
    return 1;  // no continuous collision detection in these worlds
  }

  void getAllContactManifolds(btManifoldArray& manifolds) override {
    for (Sphere& s : spheres_)
      if (s.manifold) manifolds.push_back(s.manifold);
  }

 private:
  struct Sphere {
    btPersistentManifold* manifold = nullptr;
    Eigen::Vector3d p_M = Eigen::Vector3d::Zero();  // its centre in the mesh's frame [m] when last measured
    double slack_m = 0;                              // how far it may move from there before it is measured again
    bool measured = false;
    bool within_reach = false;
  };

  void release(Sphere& s) {
    if (!s.manifold) return;
    m_dispatcher->releaseManifold(s.manifold);
    s.manifold = nullptr;
  }

  bool mesh_first_;
  const ShellSpheres* shell_;
  const MeshDistance* mesh_;
  std::vector<Sphere> spheres_;
  NearFaces faces_;
};

// The dispatcher's pool hands out blocks the size of its largest built-in algorithm, the
// compound one among them.
static_assert(sizeof(ShellMeshAlgorithm) <= sizeof(btCompoundCollisionAlgorithm));

}  // namespace

struct ShellMeshContact::CreateFunc final : btCollisionAlgorithmCreateFunc {
  CreateFunc(btCollisionAlgorithmCreateFunc* fallback, bool mesh_first) : fallback(fallback) { m_swapped = mesh_first; }

  btCollisionAlgorithm* CreateCollisionAlgorithm(btCollisionAlgorithmConstructionInfo& ci, const btCollisionObjectWrapper* w0,
                                                 const btCollisionObjectWrapper* w1) override {
    const btCollisionObjectWrapper* shell = m_swapped ? w1 : w0;
    const btCollisionObjectWrapper* mesh = m_swapped ? w0 : w1;
    const auto* spheres = static_cast<const ShellSpheres*>(shell->getCollisionShape()->getUserPointer());
    const auto* distance = static_cast<const MeshDistance*>(mesh->getCollisionShape()->getUserPointer());
    if (!spheres || !distance) return fallback->CreateCollisionAlgorithm(ci, w0, w1);
    void* memory = ci.m_dispatcher1->allocateCollisionAlgorithm(sizeof(ShellMeshAlgorithm));
    return new (memory) ShellMeshAlgorithm(ci, w0, w1, m_swapped, *spheres, *distance);
  }

  btCollisionAlgorithmCreateFunc* fallback;
};

ShellMeshContact::ShellMeshContact(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config)
    : shell_first_(std::make_unique<CreateFunc>(config.getCollisionAlgorithmCreateFunc(COMPOUND_SHAPE_PROXYTYPE, TRIANGLE_MESH_SHAPE_PROXYTYPE), false)),
      mesh_first_(std::make_unique<CreateFunc>(config.getCollisionAlgorithmCreateFunc(TRIANGLE_MESH_SHAPE_PROXYTYPE, COMPOUND_SHAPE_PROXYTYPE), true)) {
  dispatcher.registerCollisionCreateFunc(COMPOUND_SHAPE_PROXYTYPE, TRIANGLE_MESH_SHAPE_PROXYTYPE, shell_first_.get());
  dispatcher.registerCollisionCreateFunc(TRIANGLE_MESH_SHAPE_PROXYTYPE, COMPOUND_SHAPE_PROXYTYPE, mesh_first_.get());
}

ShellMeshContact::~ShellMeshContact() = default;

}  // namespace arthro::sim::internal
