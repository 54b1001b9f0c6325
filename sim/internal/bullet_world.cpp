// sim::World on Bullet 3 (double precision), with the collision algorithms it registers on
// Bullet's dispatcher (sim/internal/shell_collision.h, sim/internal/node_field_contact.h).
//
// Units: Bullet works in `length_scale` units per metre (SI when 1). Converting: lengths and
// velocities times s, forces times s (mass is unscaled), torques and inertias times s^2;
// stiffness (N/m) and damping (N s/m) are unchanged.
//
// Frames: Bullet needs each moving body's frame at its centre of mass along its principal axes
// (P). The model's body frame B (the mesh frame) sits in a compound shape at X_PB; states are
// reported for B.
#include <btBulletDynamicsCommon.h>
#include <Eigen/Eigenvalues>
#include <BulletCollision/CollisionShapes/btTriangleIndexVertexArray.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <limits>
#include <memory>
#include <sstream>

#include "common/error.h"
#include "sim/convex_decomposition.h"
#include "sim/internal/node_field_contact.h"
#include "sim/internal/shell_collision.h"
#include "sim/ligament_law.h"
#include "sim/world.h"

namespace arthro::sim {

namespace {

constexpr int kDynamicGroup = 1;
constexpr int kStaticGroup = 2;
constexpr int kNodeGroup = 64;
// Contact breaking distance as a fraction of each shape's size (Bullet's default is 0.02).
constexpr double kContactBreakingFactor = 1e-6;

btVector3 bt(const Eigen::Vector3d& v, double scale = 1.0) { return {v.x() * scale, v.y() * scale, v.z() * scale}; }
Eigen::Vector3d eig(const btVector3& v, double scale = 1.0) { return {v.x() / scale, v.y() / scale, v.z() / scale}; }

btTransform bt(const Eigen::Isometry3d& X, double scale) {
  const Eigen::Matrix3d& R = X.linear();
  btMatrix3x3 basis(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  return btTransform(basis, bt(Eigen::Vector3d(X.translation()), scale));
}

Eigen::Isometry3d eig(const btTransform& T, double scale) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = b[r][c];
  X.translation() = eig(T.getOrigin(), scale);
  return X;
}

std::string at_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, " at t = %.4f s", t);
  return buf;
}

}  // namespace

namespace internal {

class BulletWorld {
 public:
  explicit BulletWorld(const Model& model);
  ~BulletWorld();
  const Model& model() const { return model_; }
  const State& state() const { return state_; }
  void step();
  void apply_wrench(int body, const Eigen::Vector3d& torque_W, const Eigen::Vector3d& force_W);

 private:
  struct Chain {
    std::unique_ptr<btSphereShape> shape;
    std::vector<std::unique_ptr<btRigidBody>> nodes;
  };
  // Where a segment end is and how fast it moves, in Bullet units.
  struct End {
    btVector3 p, v;
    btRigidBody* body = nullptr;  // null for a world point
  };

  btCollisionShape* make_shape(const Body& b);
  btCollisionShape* own(btCollisionShape* s) {
    shapes_.emplace_back(s);
    return s;
  }
  void add_body(const Body& b);
  void add_tissue(const Tissue& t);
  End attachment_end(const Attachment& a) const;
  End node_end(const btRigidBody* n) const;
  // Tissue i's length, tension and end forces at the current state into `ts`; the forces it
  // exerts on bodies and nodes are queued in pushes_ for the next step.
  void tissue_forces(std::size_t i, double t, TissueState& ts);
  void apply_loads(double t);
  void read_state();
  void guard() const;

  Model model_;
  double s_ = 1.0;
  // What the shell-against-mesh contact reads; declared before the dispatcher, so that they
  // outlive every algorithm it makes.
  std::deque<ShellSpheres> shell_spheres_;
  std::deque<MeshDistance> mesh_distances_;
  std::unique_ptr<ShellMeshContact> shell_contact_;
  std::deque<NodeSurface> node_surfaces_;
  std::unique_ptr<NodeFieldContact> node_contact_;
  std::unique_ptr<btDefaultCollisionConfiguration> config_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver_;
  std::unique_ptr<btDiscreteDynamicsWorld> world_;
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btTriangleIndexVertexArray>> mesh_arrays_;
  std::vector<std::vector<btScalar>> mesh_vertices_;
  std::vector<std::vector<int>> mesh_indices_;
  std::vector<std::unique_ptr<btRigidBody>> bodies_;
  std::vector<Eigen::Isometry3d> X_PB_;   // body frame in Bullet's principal frame (metres)
  std::vector<Chain> chains_;
  // A force (Bullet units) at an offset from a body's centre of mass.
  struct Push {
    btRigidBody* body;
    btVector3 force, at;
  };
  std::vector<Push> pushes_;  // tissue forces of the current state, applied by the next step
  struct ChainScratch {
    std::vector<End> ends;
    std::vector<double> len, rate;
    std::vector<btVector3> dir;
  };
  ChainScratch scratch_;  // tissue_forces' working arrays
  struct Wrench {
    btRigidBody* body;
    btVector3 torque, force;
  };
  std::vector<Wrench> wrenches_;  // controller inputs for the next step only
  std::vector<std::unique_ptr<ForceField>> fields_;  // this world's clones of the model's
  std::vector<BodyWrench> field_wrenches_;            // their forces at the current state, for the next step
  State state_;
};

BulletWorld::BulletWorld(const Model& model) : model_(model), s_(model.solver.length_scale) {
  check_model(model_);
  config_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(config_.get());
  if (model_.solver.cull_shell_spheres) shell_contact_ = std::make_unique<ShellMeshContact>(*dispatcher_, *config_);
  if (std::any_of(model_.bodies.begin(), model_.bodies.end(), [](const Body& b) { return b.node_surface != nullptr; }))
    node_contact_ = std::make_unique<NodeFieldContact>(*dispatcher_, *config_);
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btSequentialImpulseConstraintSolver>();
  world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(), config_.get());
  world_->setGravity(bt(model_.gravity_W, s_));
  btContactSolverInfo& info = world_->getSolverInfo();
  const SolverSettings& ss = model_.solver;
  info.m_timeStep = ss.time_step_s;
  info.m_numIterations = ss.iterations;
  info.m_erp = ss.erp;
  info.m_erp2 = ss.erp;
  info.m_splitImpulse = ss.split_impulse ? 1 : 0;
  info.m_splitImpulsePenetrationThreshold = -std::abs(ss.split_impulse_penetration_threshold_m) * s_;
  info.m_restitutionVelocityThreshold = ss.restitution_velocity_threshold_m_per_s * s_;
  info.m_linearSlop = 0;
  // Bullet drops restitution from a contact point older than this many steps. At a 1 ms step a
  // ball's contact point is created a few steps before it touches (the manifold keeps points
  // within the breaking threshold), so the default (2) loses most of every bounce; resting
  // contacts stay quiet through restitution_velocity_threshold_m_per_s instead.
  info.m_restingContactRestitutionThreshold = std::numeric_limits<int>::max();
  // No speculative contacts: Bullet keeps contact points up to a small positive distance and
  // then subtracts distance / time step from the bounce velocity (a ball 0.1 mm above the
  // ground at 4.4 m/s loses 2.4 % of its rebound). Points exist only once shapes touch.
  // The threshold is a Bullet global every world reads, and sweeps and sensitivity studies build
  // worlds on several threads: it is written once, before the first world exists (a function
  // static's initialisation runs once, the other threads waiting for it).
  static const bool threshold_set = [] {
    gContactBreakingThreshold = kContactBreakingFactor;
    return true;
  }();
  (void)threshold_set;

  for (const Body& b : model_.bodies) add_body(b);
  for (const auto& [i, j] : model_.no_collision) {
    bodies_[static_cast<std::size_t>(i)]->setIgnoreCollisionCheck(bodies_[static_cast<std::size_t>(j)].get(), true);
    bodies_[static_cast<std::size_t>(j)]->setIgnoreCollisionCheck(bodies_[static_cast<std::size_t>(i)].get(), true);
  }
  for (const Tissue& t : model_.tissues) add_tissue(t);
  for (const auto& f : model_.force_fields) fields_.push_back(f->clone());
  read_state();
}

BulletWorld::~BulletWorld() {
  for (auto& c : chains_)
    for (auto& n : c.nodes) world_->removeRigidBody(n.get());
  for (auto& b : bodies_) world_->removeRigidBody(b.get());
}

btCollisionShape* BulletWorld::make_shape(const Body& b) {
  const Shape& s = b.shape;
  const double m = s.margin_m * s_;
  switch (s.kind) {
    case ShapeKind::sphere: return own(new btSphereShape(s.radius_m * s_));
    case ShapeKind::box: {
      auto* box = new btBoxShape(bt(s.half_extents_m, s_));
      box->setMargin(std::min(m, 0.5 * s.half_extents_m.minCoeff() * s_));
      return own(box);
    }
    case ShapeKind::cylinder: {
      auto* cyl = new btCylinderShapeZ(btVector3(s.radius_m, s.radius_m, s.half_extents_m.z()) * s_);
      cyl->setMargin(std::min(m, 0.5 * std::min(s.radius_m, s.half_extents_m.z()) * s_));
      return own(cyl);
    }
    case ShapeKind::plane: return own(new btStaticPlaneShape(bt(s.normal.normalized()), s.offset_m * s_));
    case ShapeKind::mesh: {
      auto& vertices = mesh_vertices_.emplace_back();
      auto& indices = mesh_indices_.emplace_back();
      vertices.reserve(static_cast<std::size_t>(s.mesh.V.size()));
      for (Eigen::Index v = 0; v < s.mesh.num_vertices(); ++v)
        for (int k = 0; k < 3; ++k) vertices.push_back(s.mesh.V(v, k) * s_);
      for (Eigen::Index f = 0; f < s.mesh.num_faces(); ++f)
        for (int k = 0; k < 3; ++k) indices.push_back(s.mesh.F(f, k));
      auto& array = mesh_arrays_.emplace_back(std::make_unique<btTriangleIndexVertexArray>(
          static_cast<int>(s.mesh.num_faces()), indices.data(), 3 * static_cast<int>(sizeof(int)), static_cast<int>(s.mesh.num_vertices()),
          vertices.data(), 3 * static_cast<int>(sizeof(btScalar))));
      auto* tri = new btBvhTriangleMeshShape(array.get(), true);
      tri->setMargin(m);
      return own(tri);
    }
    case ShapeKind::sphere_shell: {
      // Bullet's compound algorithm walks every child of a compound for every overlapping pair,
      // each step: hundreds of spheres against a mesh and each tissue node cost that many
      // visits. Spheres grouped into sub-compounds by a coarse grid keep those walks short.
      auto* sphere = own(new btSphereShape(s.radius_m * s_));
      const double cell = std::max(8.0 * s.radius_m, 0.01);
      std::map<std::array<long, 3>, std::vector<Eigen::Index>> cells;
      for (Eigen::Index i = 0; i < s.centres_B.rows(); ++i) {
        std::array<long, 3> key;
        for (int k = 0; k < 3; ++k) key[static_cast<std::size_t>(k)] = std::lround(std::floor(s.centres_B(i, k) / cell));
        cells[key].push_back(i);
      }
      auto* compound = new btCompoundShape(true, static_cast<int>(cells.size()));
      own(compound);
      for (const auto& [key, members] : cells) {
        auto* group = new btCompoundShape(true, static_cast<int>(members.size()));
        own(group);
        for (const Eigen::Index i : members) {
          btTransform T = btTransform::getIdentity();
          T.setOrigin(bt(Eigen::Vector3d(s.centres_B.row(i).transpose()), s_));
          group->addChildShape(T, sphere);
        }
        compound->addChildShape(btTransform::getIdentity(), group);
      }
      return compound;
    }
    case ShapeKind::convex_decomposition: {
      std::vector<TriMesh> hulls;
      try {
        hulls = convex_decomposition(s.mesh, s.clusters, s.concavity_m);
      } catch (const ProcessError& e) {
        throw ProcessError("body '" + b.name + "': " + e.what());
      }
      auto* compound = new btCompoundShape(true, static_cast<int>(hulls.size()));
      own(compound);
      for (const TriMesh& h : hulls) {
        auto* hull = new btConvexHullShape();
        for (Eigen::Index v = 0; v < h.num_vertices(); ++v) hull->addPoint(bt(Eigen::Vector3d(h.V.row(v).transpose()), s_), false);
        hull->recalcLocalAabb();
        hull->setMargin(m);
        own(hull);
        compound->addChildShape(btTransform::getIdentity(), hull);
      }
      return compound;
    }
  }
  throw InputError("body '" + b.name + "': unknown shape kind");
}

void BulletWorld::add_body(const Body& b) {
  btCollisionShape* shape = make_shape(b);
  std::unique_ptr<btRigidBody> rb;
  if (b.fixed) {
    if (shell_contact_ && b.shape.kind == ShapeKind::mesh) {
      MeshDistance& d = mesh_distances_.emplace_back();
      d.distance = std::make_unique<mesh::SignedDistance>(b.shape.mesh);
      d.units_per_m = s_;
      shape->setUserPointer(&d);
    }
    btRigidBody::btRigidBodyConstructionInfo ci(0.0, nullptr, shape);
    ci.m_startWorldTransform = bt(b.X_WB, s_);
    rb = std::make_unique<btRigidBody>(ci);
    X_PB_.push_back(Eigen::Isometry3d::Identity());
  } else {
    // Principal frame P: origin at the COM, axes the inertia's eigenvectors (right-handed).
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(b.I_com_B);
    Eigen::Matrix3d R = es.eigenvectors();
    if (R.determinant() < 0) R.col(2) = -R.col(2);
    Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();
    X_BP.linear() = R;
    X_BP.translation() = b.p_B_com;
    const Eigen::Isometry3d X_PB = X_BP.inverse();
    btCompoundShape* compound = nullptr;
    if (b.shape.kind == ShapeKind::sphere_shell) {
      // The shell's groups go straight into the body's compound: one level fewer for Bullet's
      // compound algorithm to walk for every pair the shell is in.
      auto* groups = static_cast<btCompoundShape*>(shape);
      compound = new btCompoundShape(true, groups->getNumChildShapes());
      for (int g = 0; g < groups->getNumChildShapes(); ++g)
        compound->addChildShape(bt(X_PB, s_) * groups->getChildTransform(g), groups->getChildShape(g));
      if (shell_contact_ && groups->getNumChildShapes() > 0) {
        // The shell-against-mesh contact wants the spheres one by one (they share one shape).
        ShellSpheres& spheres = shell_spheres_.emplace_back();
        spheres.sphere = static_cast<const btSphereShape*>(static_cast<const btCompoundShape*>(groups->getChildShape(0))->getChildShape(0));
        for (Eigen::Index i = 0; i < b.shape.centres_B.rows(); ++i)
          spheres.X_OS.push_back(bt(X_PB * Eigen::Translation3d(Eigen::Vector3d(b.shape.centres_B.row(i).transpose())), s_));
        compound->setUserPointer(&spheres);
      }
    } else {
      compound = new btCompoundShape(false, 1);
      compound->addChildShape(bt(X_PB, s_), shape);
    }
    own(compound);
    const Eigen::Vector3d inertia = es.eigenvalues() * s_ * s_;
    btRigidBody::btRigidBodyConstructionInfo ci(b.mass_kg, nullptr, compound, bt(inertia));
    ci.m_startWorldTransform = bt(b.X_WB * X_BP, s_);
    rb = std::make_unique<btRigidBody>(ci);
    rb->setLinearVelocity(bt(b.v_W_com, s_));
    rb->setAngularVelocity(bt(b.w_W));
    rb->setDamping(b.linear_damping, b.angular_damping);
    X_PB_.push_back(X_PB);
  }
  rb->setRestitution(b.material.restitution);
  rb->setFriction(b.material.friction);
  if (b.material.contact_stiffness_N_per_m > 0.0) rb->setContactStiffnessAndDamping(b.material.contact_stiffness_N_per_m, b.material.contact_damping_Ns_per_m);
  rb->setActivationState(DISABLE_DEACTIVATION);
  rb->setUserIndex(static_cast<int>(bodies_.size()) + 1);
  if (node_contact_ && b.node_surface) {
    NodeSurface& ns = node_surfaces_.emplace_back();
    ns.field = b.node_surface;
    ns.X_BO = X_PB_.back().inverse();  // Bullet's frame of the body: its principal frame P (B itself when fixed)
    ns.units_per_m = s_;
    rb->setUserPointer(&ns);
  }
  const int nodes = b.touches_tissue ? kNodeGroup : 0;
  if (b.fixed) world_->addRigidBody(rb.get(), kStaticGroup, kDynamicGroup | nodes);
  else world_->addRigidBody(rb.get(), kDynamicGroup, kDynamicGroup | kStaticGroup | nodes);
  bodies_.push_back(std::move(rb));
}

void BulletWorld::add_tissue(const Tissue& t) {
  Chain chain;
  if (t.nodes > 0) {
    // Initial path: origin, via points, insertion; nodes evenly spaced along it.
    chain.shape = std::make_unique<btSphereShape>(t.node_radius_m * s_);
    const double inertia = 0.4 * t.node_mass_kg * t.node_radius_m * t.node_radius_m * s_ * s_;
    for (const Eigen::Vector3d& p : initial_chain(model_, t)) {
      btRigidBody::btRigidBodyConstructionInfo ci(t.node_mass_kg, nullptr, chain.shape.get(), btVector3(inertia, inertia, inertia));
      ci.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), bt(p, s_));
      auto node = std::make_unique<btRigidBody>(ci);
      node->setAngularFactor(0.0);  // nodes slide, they do not roll
      node->setFriction(t.node_friction);
      node->setRestitution(0.0);
      node->setDamping(t.node_damping, 0.0);
      node->setActivationState(DISABLE_DEACTIVATION);
      node->setUserIndex(0);  // a node, not a body (bodies carry their index + 1)
      world_->addRigidBody(node.get(), kNodeGroup, kDynamicGroup | kStaticGroup);
      chain.nodes.push_back(std::move(node));
    }
  }
  chains_.push_back(std::move(chain));
}

BulletWorld::End BulletWorld::attachment_end(const Attachment& a) const {
  if (a.body < 0) return {bt(a.p_B, s_), btVector3(0, 0, 0), nullptr};
  btRigidBody* rb = bodies_[a.body].get();
  const btVector3 p = rb->getWorldTransform() * bt(Eigen::Vector3d(X_PB_[a.body] * a.p_B), s_);
  return {p, rb->getVelocityInLocalPoint(p - rb->getCenterOfMassPosition()), model_.bodies[a.body].fixed ? nullptr : rb};
}

BulletWorld::End BulletWorld::node_end(const btRigidBody* n) const {
  return {n->getCenterOfMassPosition(), n->getLinearVelocity(), const_cast<btRigidBody*>(n)};
}

void BulletWorld::tissue_forces(std::size_t i, double t, TissueState& ts) {
  const Tissue& tissue = model_.tissues[i];
  const Chain& chain = chains_[i];
  // A band of one segment with via points runs through them (fixed on their bones) under one
  // law on the whole path's length, as in the equilibrium model.
  const bool pulleys = tissue.nodes == 0 && !tissue.via.empty();
  const int segments = pulleys ? static_cast<int>(tissue.via.size()) + 1 : tissue.nodes + 1;
  const double k = tissue.stiffness_N_per_m * segments;
  const double c = tissue.damping_Ns_per_m * segments;
  const double rest = tissue.slack_length_m / segments;
  const double active = tissue.kind == TissueKind::muscle ? tissue.activation.at(t, 0.0) : 0.0;
  const double active_force = active * tissue.max_isometric_force_N;

  ts.activation = active;
  ts.tension_N = 0;
  ts.p_W_nodes.clear();
  for (const auto& n : chain.nodes) ts.p_W_nodes.push_back(eig(n->getCenterOfMassPosition(), s_));

  // The chain's ends and points in order: origin, nodes (or via points), insertion; each segment's length, unit
  // direction and rate of lengthening (this world's scratch, reused from tissue to tissue).
  std::vector<End>& ends = scratch_.ends;
  ends.clear();
  ends.push_back(attachment_end(tissue.origin));
  for (const auto& n : chain.nodes) ends.push_back(node_end(n.get()));
  if (pulleys)
    for (const Attachment& v : tissue.via) {
      ends.push_back(attachment_end(v));
      ts.p_W_nodes.push_back(eig(ends.back().p, s_));
    }
  ends.push_back(attachment_end(tissue.insertion));
  std::vector<double>& len = scratch_.len;
  std::vector<double>& rate = scratch_.rate;
  std::vector<btVector3>& dir = scratch_.dir;
  len.assign(static_cast<std::size_t>(segments), 0.0);
  rate.assign(static_cast<std::size_t>(segments), 0.0);
  dir.assign(static_cast<std::size_t>(segments), btVector3(0, 0, 0));
  double L = 0, L_rate = 0;
  for (std::size_t sgm = 0; sgm < len.size(); ++sgm) {
    const btVector3 d = ends[sgm + 1].p - ends[sgm].p;
    len[sgm] = d.length() / s_;
    if (len[sgm] > 0) {
      dir[sgm] = d / (len[sgm] * s_);
      rate[sgm] = (ends[sgm + 1].v - ends[sgm].v).dot(dir[sgm]) / s_;
    }
    L += len[sgm];
    L_rate += rate[sgm];
  }
  ts.length_m = L;
  const bool whole = tissue.whole_length && tissue.nodes > 0;
  // The whole chain's elastic force, in every segment alike (Tissue's whole-length law).
  double whole_tension = 0;
  if (whole || pulleys) {
    const double kw = tissue.stiffness_N_per_m, elastic = tissue.toe_strain > 0 ? blankevoort_tension(L, tissue.slack_length_m, kw * tissue.slack_length_m, tissue.toe_strain)
                                                                                : kw * (L - tissue.slack_length_m);
    whole_tension = std::max(0.0, elastic + tissue.damping_Ns_per_m * L_rate);
  }
  for (int sgm = 0; sgm < segments; ++sgm) {
    const auto si = static_cast<std::size_t>(sgm);
    const End& a = ends[si];
    const End& b = ends[si + 1];
    double tension = active_force;
    const btVector3 u = dir[si];
    if (whole) {
      // The segments' own damping on how each departs from the mean rate: zero at rest, it
      // damps the nodes' motion along the chain, which the whole length's damping does not.
      tension += whole_tension + tissue.chain_regularisation_N_per_m * len[si] + tissue.chain_spacing_N_per_m * (len[si] - L / segments) +
                 c * (rate[si] - L_rate / segments);
    } else if (pulleys) {
      tension += whole_tension;
    } else if (len[si] > 0) {
      // Blankevoort's curve per segment (the whole tissue's stiffness per unit strain is k rest).
      const double elastic = tissue.toe_strain > 0 ? blankevoort_tension(len[si], rest, k * rest, tissue.toe_strain) : k * (len[si] - rest);
      tension += std::max(0.0, elastic + c * rate[si]);
    }
    ts.tension_N += tension / segments;
    const btVector3 f = u * (tension * s_);  // pulls a towards b and b towards a
    if (sgm == 0) ts.f_W_origin = eig(f, s_);
    if (sgm + 1 == segments) {
      ts.f_W_insertion = -eig(f, s_);
      ts.u_W_insertion = len[si] > 0 ? Eigen::Vector3d(-eig(u)) : Eigen::Vector3d::Zero();
    }
    if (a.body) pushes_.push_back({a.body, f, a.p - a.body->getCenterOfMassPosition()});
    if (b.body) pushes_.push_back({b.body, -f, b.p - b.body->getCenterOfMassPosition()});
  }
}

void BulletWorld::apply_loads(double t) {
  for (const Load& l : model_.loads) {
    btRigidBody* rb = bodies_[l.body].get();
    const double scale = l.profile.at(t, 1.0);
    const Eigen::Matrix3d R_WB = eig(rb->getWorldTransform(), s_).linear() * X_PB_[l.body].linear();
    const Eigen::Vector3d f = scale * (l.frame == LoadFrame::body ? Eigen::Vector3d(R_WB * l.force_N) : l.force_N);
    const Eigen::Vector3d tau = scale * (l.frame == LoadFrame::body ? Eigen::Vector3d(R_WB * l.torque_Nm) : l.torque_Nm);
    const btVector3 p = rb->getWorldTransform() * bt(Eigen::Vector3d(X_PB_[l.body] * l.p_B), s_);
    rb->applyForce(bt(f, s_), p - rb->getCenterOfMassPosition());
    rb->applyTorque(bt(tau, s_ * s_));
  }
}

void BulletWorld::apply_wrench(int body, const Eigen::Vector3d& torque_W, const Eigen::Vector3d& force_W) {
  if (body < 0 || body >= static_cast<int>(bodies_.size())) throw InputError("apply_wrench: no body " + std::to_string(body));
  if (!torque_W.allFinite() || !force_W.allFinite()) throw ProcessError("apply_wrench: non-finite wrench on body '" + model_.bodies[body].name + "'" + at_time(state_.time_s));
  if (model_.bodies[body].fixed) return;
  wrenches_.push_back({bodies_[body].get(), bt(torque_W, s_ * s_), bt(force_W, s_)});
}

void BulletWorld::step() {
  const double t = state_.time_s;
  // The tissue forces of this state were computed when it was read (read_state).
  for (const Push& push : pushes_) push.body->applyForce(push.force, push.at);
  for (const Wrench& w : wrenches_) {
    w.body->applyTorque(w.torque);
    w.body->applyCentralForce(w.force);
  }
  wrenches_.clear();
  for (std::size_t i = 0; i < field_wrenches_.size(); ++i) {
    if (model_.bodies[i].fixed) continue;
    bodies_[i]->applyTorque(bt(field_wrenches_[i].torque_Nm, s_ * s_));
    bodies_[i]->applyCentralForce(bt(field_wrenches_[i].force_N, s_));
  }
  apply_loads(t);
  world_->stepSimulation(model_.solver.time_step_s, 0, model_.solver.time_step_s);
  state_.time_s = t + model_.solver.time_step_s;
  read_state();
  guard();
}

void BulletWorld::read_state() {
  state_.bodies.resize(bodies_.size());
  double energy = 0;
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const btRigidBody* rb = bodies_[i].get();
    BodyState& bs = state_.bodies[i];
    bs.X_WB = eig(rb->getWorldTransform(), s_) * X_PB_[i];
    bs.v_W_com = eig(rb->getLinearVelocity(), s_);
    bs.w_W = eig(rb->getAngularVelocity());
    if (!model_.bodies[i].fixed) {
      const Eigen::Matrix3d R = bs.X_WB.linear();
      const Eigen::Matrix3d I_W = R * model_.bodies[i].I_com_B * R.transpose();
      energy += 0.5 * model_.bodies[i].mass_kg * bs.v_W_com.squaredNorm() + 0.5 * bs.w_W.dot(I_W * bs.w_W);
    }
  }
  state_.tissues.resize(chains_.size());
  pushes_.clear();
  for (std::size_t i = 0; i < chains_.size(); ++i) {
    tissue_forces(i, state_.time_s, state_.tissues[i]);
    for (const auto& n : chains_[i].nodes) energy += 0.5 * model_.tissues[i].node_mass_kg * eig(n->getLinearVelocity(), s_).squaredNorm();
  }
  state_.kinetic_energy_J = energy;
  int contacts = 0;
  state_.body_contacts.clear();
  for (int m = 0; m < dispatcher_->getNumManifolds(); ++m) {
    const btPersistentManifold* pm = dispatcher_->getManifoldByIndexInternal(m);
    // Bodies carry their index + 1 as user index, tissue nodes 0.
    const int a = pm->getBody0()->getUserIndex() - 1, b = pm->getBody1()->getUserIndex() - 1;
    for (int c = 0; c < pm->getNumContacts(); ++c) {
      const btManifoldPoint& cp = pm->getContactPoint(c);
      if (cp.getDistance() > 0) continue;
      ++contacts;
      if (a < 0 || b < 0) continue;
      ContactPoint out;
      out.body_a = a;
      out.body_b = b;
      out.p_W = 0.5 * (eig(cp.getPositionWorldOnA(), s_) + eig(cp.getPositionWorldOnB(), s_));
      out.n_W = eig(cp.m_normalWorldOnB);
      out.penetration_m = -cp.getDistance() / s_;
      out.force_N = cp.getAppliedImpulse() / (s_ * model_.solver.time_step_s);
      state_.body_contacts.push_back(out);
    }
  }
  if (!fields_.empty()) {
    field_wrenches_.assign(bodies_.size(), BodyWrench{});
    const std::size_t first = state_.body_contacts.size();
    for (const auto& f : fields_) f->add(model_, state_, field_wrenches_, state_.body_contacts);
    contacts += static_cast<int>(state_.body_contacts.size() - first);
  }
  state_.contacts = contacts;
}

void BulletWorld::guard() const {
  const double t = state_.time_s;
  for (std::size_t i = 0; i < state_.bodies.size(); ++i) {
    const BodyState& b = state_.bodies[i];
    if (!b.X_WB.matrix().allFinite() || !b.v_W_com.allFinite() || !b.w_W.allFinite())
      throw ProcessError("simulation diverged" + at_time(t) + ": body '" + model_.bodies[i].name + "' has a non-finite pose or velocity (reduce time_step_s or stiffness)");
  }
  for (std::size_t i = 0; i < state_.tissues.size(); ++i) {
    const TissueState& ts = state_.tissues[i];
    const Tissue& tissue = model_.tissues[i];
    bool finite = std::isfinite(ts.length_m) && std::isfinite(ts.tension_N);
    for (const auto& p : ts.p_W_nodes) finite = finite && p.allFinite();
    if (!finite) throw ProcessError("simulation diverged" + at_time(t) + ": tissue '" + tissue.name + "' has non-finite nodes or tension (reduce time_step_s or stiffness)");
    if (tissue.overstretch_limit > 0 && tissue.slack_length_m > 0 && ts.length_m > tissue.overstretch_limit * tissue.slack_length_m) {
      std::ostringstream msg;
      msg << "simulation stopped" << at_time(t) << ": tissue '" << tissue.name << "' is stretched to " << ts.length_m / tissue.slack_length_m
          << " times its slack length (limit " << tissue.overstretch_limit << ")";
      throw ProcessError(msg.str());
    }
  }
  if (!(state_.kinetic_energy_J <= model_.solver.max_kinetic_energy_J)) {
    // Name the body (or tissue) that carries the most kinetic energy.
    std::string who = "?";
    double most = -1;
    for (std::size_t i = 0; i < state_.bodies.size(); ++i) {
      if (model_.bodies[i].fixed) continue;
      const double e = 0.5 * model_.bodies[i].mass_kg * state_.bodies[i].v_W_com.squaredNorm();
      if (!(e <= most)) most = e, who = "body '" + model_.bodies[i].name + "'";
    }
    for (std::size_t i = 0; i < chains_.size(); ++i)
      for (const auto& n : chains_[i].nodes) {
        const double e = 0.5 * model_.tissues[i].node_mass_kg * eig(n->getLinearVelocity(), s_).squaredNorm();
        if (!(e <= most)) most = e, who = "tissue '" + model_.tissues[i].name + "'";
      }
    std::ostringstream msg;
    msg << "simulation diverged" << at_time(t) << ": kinetic energy " << state_.kinetic_energy_J << " J exceeds max_kinetic_energy_J = "
        << model_.solver.max_kinetic_energy_J << " (most in " << who << "; reduce time_step_s or stiffness)";
    throw ProcessError(msg.str());
  }
}

}  // namespace internal

World::World(const Model& model) : impl_(std::make_unique<internal::BulletWorld>(model)) {}
World::~World() = default;
const Model& World::model() const { return impl_->model(); }
const State& World::state() const { return impl_->state(); }
void World::step() { impl_->step(); }
void World::apply_wrench(int body, const Eigen::Vector3d& torque_W, const Eigen::Vector3d& force_W) { impl_->apply_wrench(body, torque_W, force_W); }

}  // namespace arthro::sim
