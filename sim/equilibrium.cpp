#include "sim/equilibrium.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>

#include "common/error.h"
#include "sim/articular_contact.h"
#include "sim/ligament_law.h"

namespace arthro::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMm = 1e-3;          // translation parameters are millimetres
constexpr double kStep1 = 1e-5;       // finite-difference steps of the pose map (rad, mm)
constexpr double kStep2 = 1e-4;

using Mat34 = Eigen::Matrix<double, 3, 4>;
// At most kMaxFree free bones: small fixed-capacity matrices in the inner loops (no allocation).
constexpr int kMaxFree = 4;
constexpr int kMaxParams = 6 * kMaxFree;
using Jac = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxParams>;
using Row = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxParams>;
using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxParams, kMaxParams>;

Mat34 mat(const Eigen::Isometry3d& X) { return X.matrix().topRows<3>(); }
Eigen::Vector3d apply(const Mat34& M, const Eigen::Vector3d& p) { return M.leftCols<3>() * p + M.col(3); }

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

// Central differences of map(x), a function of the six parameters q[o .. o + 5] with the others
// held: first derivatives at step kStep1, second (symmetric) at kStep2. T is a scalar or a matrix.
template <class T>
struct SixDifferences {
  std::array<T, 6> d1;
  std::array<std::array<T, 6>, 6> d2;
};
template <class T, class Map>
SixDifferences<T> six_differences(const Eigen::VectorXd& q, int o, const Map& map) {
  auto at = [&](int i, double si, int j, double sj) {
    Eigen::VectorXd x = q;
    x[o + i] += si;
    if (j >= 0) x[o + j] += sj;
    return T(map(x));
  };
  SixDifferences<T> out;
  for (int i = 0; i < 6; ++i) out.d1[static_cast<std::size_t>(i)] = (at(i, kStep1, -1, 0) - at(i, -kStep1, -1, 0)) / (2 * kStep1);
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      const T v = (at(i, kStep2, j, kStep2) - at(i, kStep2, j, -kStep2) - at(i, -kStep2, j, kStep2) + at(i, -kStep2, j, -kStep2)) / (4 * kStep2 * kStep2);
      out.d2[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = v;
      out.d2[static_cast<std::size_t>(j)][static_cast<std::size_t>(i)] = v;
    }
  return out;
}

// A point of a tissue's path: fixed on a body (body < 0: the world), or a wrapping chain's
// node (node >= 0: the index of its first parameter, the node's world position in mm).
struct PathPoint {
  int body;
  Eigen::Vector3d p;
  int node = -1;
};

}  // namespace

struct JointEnergy::Impl {
  const Joint& joint;
  int n_bodies = 0;
  int n_pose = 0;                                // 6 per free bone; the nodes' parameters follow
  int n_nodes = 0;
  std::vector<int> moving;                       // body indices of the free bones, distal first
  std::vector<int> param_of;                     // per body: its first parameter, -1 when fixed
  Eigen::Isometry3d X_WA = Eigen::Isometry3d::Identity();  // proximal anatomical frame (fixed)
  std::vector<Eigen::Isometry3d> X_DR_ref;       // per body: reference pose relative to the distal bone
  std::vector<Eigen::Isometry3d> X_DR_initial;   // ... at the spec's initial pose
  std::vector<Eigen::Vector3d> pivot_B;          // per body: centre of rotation parameters (COM)
  analysis::Side side = analysis::Side::right;

  std::unique_ptr<ArticularContact> contact;
  std::vector<int> pair_frame;                   // per contact pair: the index of its relative pose X_BA among frames
  // Frames whose derivatives are taken: every body's X_WB, then each pair's X_BA.
  std::vector<std::pair<int, int>> relative;     // (b, a) per relative frame
  struct TissuePath {
    std::vector<PathPoint> points;
    double slack, k_strain, toe, max_force;
    bool muscle;
    int nodes = 0;                               // > 0: a wrapping chain, per-segment springs
    double node_radius = 0, node_mass = 0;
  };
  std::vector<TissuePath> tissues;
  // Bodies a wrapping node presses on, each with its relative frame X_BW.
  struct Toucher {
    int body, frame;
  };
  std::vector<Toucher> touchers;
  Eigen::VectorXd initial_nodes;                 // every node's world position at the spec's pose [mm]

  explicit Impl(const Joint& j) : joint(j) {}

  int size() const { return n_pose + 3 * n_nodes; }

  std::vector<Eigen::Isometry3d> poses(const Eigen::VectorXd& q) const {
    std::vector<Eigen::Isometry3d> X(static_cast<std::size_t>(n_bodies));
    for (int i = 0; i < n_bodies; ++i) X[static_cast<std::size_t>(i)] = joint.model.bodies[static_cast<std::size_t>(i)].X_WB;
    const int d = joint.distal;
    X[static_cast<std::size_t>(d)] = distal_pose(q);
    for (std::size_t m = 1; m < moving.size(); ++m) {
      const int b = moving[m];
      X[static_cast<std::size_t>(b)] = X[static_cast<std::size_t>(d)] * relative_pose(b, q);
    }
    return X;
  }

  // The distal bone's world pose: its six parameters are the joint angles and the joint
  // centre's displacement in the proximal anatomical frame.
  Eigen::Isometry3d distal_pose(const Eigen::VectorXd& q) const {
    const analysis::JointAngles angles{q[0], q[1], q[2]};
    const Eigen::Matrix3d R_AF = analysis::rotation_from_angles(angles, side);
    Eigen::Isometry3d X_AD = Eigen::Isometry3d::Identity();
    X_AD.linear() = R_AF * joint.X_DF.linear().transpose();
    X_AD.translation() = kMm * q.segment<3>(3) - X_AD.linear() * joint.p_D_centre;
    return X_WA * X_AD;
  }

  // A moving bone b other than the distal one: its pose relative to the distal bone, which
  // depends on its own six parameters only.
  Eigen::Isometry3d relative_pose(int b, const Eigen::VectorXd& q) const {
    const int o = param_of[static_cast<std::size_t>(b)];
    const Eigen::Isometry3d& ref = X_DR_ref[static_cast<std::size_t>(b)];
    const Eigen::Vector3d& c = pivot_B[static_cast<std::size_t>(b)];
    Eigen::Isometry3d X_DR = Eigen::Isometry3d::Identity();
    X_DR.linear() = exp_so3(q.segment<3>(o)) * ref.linear();
    X_DR.translation() = ref * c + kMm * q.segment<3>(o + 3) - X_DR.linear() * c;
    return X_DR;
  }

  // All derivative frames at q: world poses of every body, then the pairs' relative poses.
  std::vector<Mat34> frames(const Eigen::VectorXd& q) const {
    const std::vector<Eigen::Isometry3d> X = poses(q);
    std::vector<Mat34> out;
    out.reserve(X.size() + relative.size());
    for (const auto& x : X) out.push_back(mat(x));
    for (const auto& [b, a] : relative) {
      const Eigen::Isometry3d W = b >= 0 ? X[static_cast<std::size_t>(b)] : Eigen::Isometry3d::Identity();
      const Eigen::Isometry3d A = a >= 0 ? X[static_cast<std::size_t>(a)] : Eigen::Isometry3d::Identity();
      out.push_back(mat(W.inverse() * A));
    }
    return out;
  }

  struct Derivatives {
    std::vector<Mat34> F;                             // frames at q
    std::vector<std::vector<Mat34>> D1;               // [frame][param]
    std::vector<std::vector<std::vector<Mat34>>> D2;  // [frame][param][param]
    std::vector<std::vector<bool>> depends;           // [frame][param]
  };

  // Frames depend on the pose parameters only: derivatives in those. Each moving bone's pose
  // map (the distal bone's world pose, every other bone's pose relative to it) depends on its
  // own six parameters: its first and second derivatives are central differences of that map
  // alone, and every frame's follow from them by the product rule (a world pose is the distal
  // pose times the relative one; a pair's relative frame is one world pose inverted times
  // another).
  Derivatives derivatives(const Eigen::VectorXd& q) const {
    using M4 = Eigen::Matrix4d;
    const int n = n_pose;
    const auto un = static_cast<std::size_t>(n);
    Derivatives d;
    d.F = frames(q);
    const std::size_t nf = d.F.size();
    d.D1.assign(nf, std::vector<Mat34>(un, Mat34::Zero()));
    d.D2.assign(nf, std::vector<std::vector<Mat34>>(un, std::vector<Mat34>(un, Mat34::Zero())));
    d.depends.assign(nf, std::vector<bool>(un, false));
    // A frame and its derivatives in every pose parameter (4 x 4; derivatives have a zero last row).
    struct Diff {
      M4 X = M4::Identity();
      std::vector<M4> D1;
      std::vector<std::vector<M4>> D2;
      std::vector<bool> uses;
    };
    auto constant = [&](const M4& X) {
      Diff f;
      f.X = X;
      f.D1.assign(un, M4::Zero());
      f.D2.assign(un, std::vector<M4>(un, M4::Zero()));
      f.uses.assign(un, false);
      return f;
    };
    // Block k's map (parameters o = 6k .. o + 5) by central differences.
    auto block = [&](int o, const std::function<Eigen::Isometry3d(const Eigen::VectorXd&)>& map) {
      Diff f = constant(map(q).matrix());
      const SixDifferences<M4> dm = six_differences<M4>(q, o, [&](const Eigen::VectorXd& x) { return M4(map(x).matrix()); });
      for (std::size_t i = 0; i < 6; ++i) {
        f.D1[static_cast<std::size_t>(o) + i] = dm.d1[i];
        f.uses[static_cast<std::size_t>(o) + i] = true;
        for (std::size_t j = 0; j < 6; ++j) f.D2[static_cast<std::size_t>(o) + i][static_cast<std::size_t>(o) + j] = dm.d2[i][j];
      }
      return f;
    };
    // (Terms whose factors do not depend on the parameters are zero and skipped.)
    auto product = [&](const Diff& a, const Diff& b) {
      Diff f = constant(a.X * b.X);
      for (std::size_t i = 0; i < un; ++i) {
        f.uses[i] = a.uses[i] || b.uses[i];
        if (a.uses[i]) f.D1[i] += a.D1[i] * b.X;
        if (b.uses[i]) f.D1[i] += a.X * b.D1[i];
      }
      for (std::size_t i = 0; i < un; ++i)
        for (std::size_t j = 0; j < un; ++j) {
          if (!f.uses[i] || !f.uses[j]) continue;
          M4& v = f.D2[i][j];
          if (a.uses[i] && a.uses[j]) v += a.D2[i][j] * b.X;
          if (a.uses[i] && b.uses[j]) v += a.D1[i] * b.D1[j];
          if (a.uses[j] && b.uses[i]) v += a.D1[j] * b.D1[i];
          if (b.uses[i] && b.uses[j]) v += a.X * b.D2[i][j];
        }
      return f;
    };
    auto inverse = [&](const Diff& a) {
      const M4 V = a.X.inverse();
      Diff f = constant(V);
      f.uses = a.uses;
      for (std::size_t i = 0; i < un; ++i)
        if (f.uses[i]) f.D1[i] = -V * a.D1[i] * V;
      for (std::size_t i = 0; i < un; ++i)
        for (std::size_t j = 0; j < un; ++j)
          if (f.uses[i] && f.uses[j]) f.D2[i][j] = V * (a.D1[i] * V * a.D1[j] + a.D1[j] * V * a.D1[i] - a.D2[i][j]) * V;
      return f;
    };
    // World poses; and each moving bone's pose relative to the distal one (identity for it).
    std::vector<Diff> world(static_cast<std::size_t>(n_bodies)), rel(static_cast<std::size_t>(n_bodies));
    for (int b = 0; b < n_bodies; ++b) world[static_cast<std::size_t>(b)] = constant(joint.model.bodies[static_cast<std::size_t>(b)].X_WB.matrix());
    const auto dist = static_cast<std::size_t>(joint.distal);
    world[dist] = block(0, [&](const Eigen::VectorXd& x) { return distal_pose(x); });
    rel[dist] = constant(M4::Identity());
    for (std::size_t k = 1; k < moving.size(); ++k) {
      const int b = moving[k];
      rel[static_cast<std::size_t>(b)] = block(param_of[static_cast<std::size_t>(b)], [&](const Eigen::VectorXd& x) { return relative_pose(b, x); });
      world[static_cast<std::size_t>(b)] = product(world[dist], rel[static_cast<std::size_t>(b)]);
    }
    auto moves = [&](int b) { return b >= 0 && param_of[static_cast<std::size_t>(b)] >= 0; };
    auto keep = [&](std::size_t f, const Diff& x) {
      for (std::size_t i = 0; i < un; ++i) {
        if (!x.uses[i]) continue;
        d.D1[f][i] = x.D1[i].topRows<3>();
        d.depends[f][i] = d.D1[f][i].cwiseAbs().maxCoeff() > 0;
      }
      for (std::size_t i = 0; i < un; ++i)
        for (std::size_t j = 0; j < un; ++j)
          if (d.depends[f][i] && d.depends[f][j]) d.D2[f][i][j] = x.D2[i][j].topRows<3>();
    };
    for (int b = 0; b < n_bodies; ++b) keep(static_cast<std::size_t>(b), world[static_cast<std::size_t>(b)]);
    for (std::size_t r = 0; r < relative.size(); ++r) {
      const auto [b, a] = relative[r];
      const std::size_t f = static_cast<std::size_t>(n_bodies) + r;
      // Between two moving bones the distal pose cancels: X_WB^-1 X_WA = R_B^-1 R_A.
      if (moves(a) && moves(b)) keep(f, product(inverse(rel[static_cast<std::size_t>(b)]), rel[static_cast<std::size_t>(a)]));
      else keep(f, product(b >= 0 ? inverse(world[static_cast<std::size_t>(b)]) : constant(M4::Identity()), a >= 0 ? world[static_cast<std::size_t>(a)] : constant(M4::Identity())));
    }
    return d;
  }

  double activation_of(std::size_t t, const EnergyInputs& in) const {
    if (!tissues[t].muscle) return 0.0;
    if (!in.activation.empty()) return std::clamp(in.activation[t], 0.0, 1.0);
    return std::clamp(joint.spec.muscle_tone, 0.0, 1.0);
  }

  // The radius' pronation about the forearm axis: the radial styloid in the forearm frame, which
  // moves with the distal bone, so it depends on the radius' own parameters only (q: with the
  // radius moving; its six parameters start at radius_param()).
  double pronation(const Eigen::VectorXd& q) const {
    if (joint.radius < 0) return 0.0;
    const Eigen::Vector3d p_D = relative_pose(joint.radius, q) * joint.p_R_radial_styloid;
    return analysis::pronation_angle(joint.X_DF, p_D, joint.X_DF.inverse() * joint.p_D_radial_styloid, side);
  }
  int radius_param() const { return joint.radius < 0 ? -1 : param_of[static_cast<std::size_t>(joint.radius)]; }

  // A tissue's path points in the world at q (F: the frames at q).
  std::vector<Eigen::Vector3d> path_points(const TissuePath& path, const Eigen::VectorXd& q, const std::vector<Mat34>& F) const {
    std::vector<Eigen::Vector3d> x;
    x.reserve(path.points.size());
    for (const PathPoint& pp : path.points) {
      if (pp.node >= 0) x.push_back(kMm * q.segment<3>(pp.node));
      else x.push_back(pp.body < 0 ? pp.p : apply(F[static_cast<std::size_t>(pp.body)], pp.p));
    }
    return x;
  }
};

JointEnergy::JointEnergy(const Joint& joint) : impl_(std::make_unique<Impl>(joint)) {
  Impl& m = *impl_;
  const Model& model = joint.model;
  const JointSpec& spec = joint.spec;
  m.n_bodies = static_cast<int>(model.bodies.size());
  m.side = spec.anatomy.roles.side;
  if (model.bodies[static_cast<std::size_t>(joint.distal)].fixed) throw InputError("joint.distal: the equilibrium model needs a moving distal bone");
  m.X_WA = model.bodies[static_cast<std::size_t>(joint.proximal)].X_WB * joint.X_PA;
  m.moving.push_back(joint.distal);
  for (int i = 0; i < m.n_bodies; ++i)
    if (!model.bodies[static_cast<std::size_t>(i)].fixed && i != joint.distal) m.moving.push_back(i);
  if (m.moving.size() > static_cast<std::size_t>(kMaxFree))
    throw InputError("bones: the equilibrium model takes at most " + std::to_string(kMaxFree) + " moving bones, the spec has " + std::to_string(m.moving.size()));
  m.n_pose = 6 * static_cast<int>(m.moving.size());
  m.param_of.assign(static_cast<std::size_t>(m.n_bodies), -1);
  for (std::size_t k = 0; k < m.moving.size(); ++k) m.param_of[static_cast<std::size_t>(m.moving[k])] = 6 * static_cast<int>(k);
  m.X_DR_ref.resize(static_cast<std::size_t>(m.n_bodies));
  m.pivot_B.resize(static_cast<std::size_t>(m.n_bodies), Eigen::Vector3d::Zero());
  const Eigen::Isometry3d X_WD = model.bodies[static_cast<std::size_t>(joint.distal)].X_WB;
  for (int b : m.moving) {
    m.X_DR_ref[static_cast<std::size_t>(b)] = X_WD.inverse() * model.bodies[static_cast<std::size_t>(b)].X_WB;
    m.pivot_B[static_cast<std::size_t>(b)] = model.bodies[static_cast<std::size_t>(b)].p_B_com;
  }
  m.X_DR_initial = m.X_DR_ref;

  // Contact (sim/articular_contact.h). Wrapping chains press on every bone tissue touches whose
  // surface is closed (an open test shape's signed distance has no inside): those need a field
  // to the node radius.
  const std::size_t nb = spec.anatomy.bones.size();
  // A chain wraps when its tissue says so, else when equilibrium.wrap does.
  auto wraps_tissue = [&](std::size_t t) { return model.tissues[t].nodes > 0 && spec.anatomy.tissues[t].wrap.value_or(spec.equilibrium.wrap); };
  bool wraps = false;
  for (std::size_t t = 0; t < model.tissues.size(); ++t) wraps = wraps || wraps_tissue(t);
  const std::vector<double> band = wraps ? node_bands(joint) : std::vector<double>(nb, 0.0);
  m.contact = std::make_unique<ArticularContact>(joint, band);
  for (const ContactPair& pr : m.contact->pairs()) {
    m.pair_frame.push_back(m.n_bodies + static_cast<int>(m.relative.size()));
    m.relative.push_back({pr.b >= 0 ? pr.b : -1, pr.a});
  }
  if (wraps)
    for (std::size_t b = 0; b < nb; ++b) {
      if (!(band[b] > 0) || !m.contact->field(static_cast<int>(b))) continue;
      m.touchers.push_back({static_cast<int>(b), m.n_bodies + static_cast<int>(m.relative.size())});
      m.relative.push_back({static_cast<int>(b), -1});
    }
  std::vector<Eigen::Vector3d> node_start;

  // Tissues along their paths: origin, via points (fixed on their bones), insertion.
  for (std::size_t t = 0; t < model.tissues.size(); ++t) {
    const Tissue& tissue = model.tissues[t];
    Impl::TissuePath path;
    path.points.push_back({tissue.origin.body, tissue.origin.p_B});
    if (wraps_tissue(t)) {
      // The dynamic model's chain: nodes evenly spaced along origin, via points, insertion.
      for (const Eigen::Vector3d& x : initial_chain(model, tissue)) {
        path.points.push_back({-1, Eigen::Vector3d::Zero(), m.n_pose + 3 * static_cast<int>(node_start.size())});
        node_start.push_back(x);
      }
      path.nodes = tissue.nodes;
      path.node_radius = tissue.node_radius_m;
      path.node_mass = tissue.node_mass_kg;
    } else {
      for (const Attachment& v : tissue.via) path.points.push_back({v.body, v.p_B});
    }
    path.points.push_back({tissue.insertion.body, tissue.insertion.p_B});
    path.slack = tissue.slack_length_m;
    path.k_strain = tissue.stiffness_N_per_m * tissue.slack_length_m;
    path.toe = tissue.toe_strain;
    path.max_force = tissue.max_isometric_force_N;
    path.muscle = tissue.kind == TissueKind::muscle;
    m.tissues.push_back(std::move(path));
  }
  m.n_nodes = static_cast<int>(node_start.size());
  // An initial path through bone puts nodes inside it: each such node is first moved out along
  // the field's gradient (to the nearest surface, plus its radius), as the dynamic model's
  // contact pushes it out. Reported nowhere: the relaxation that follows moves them anyway.
  for (std::size_t t = 0; t < m.tissues.size(); ++t) {
    const Impl::TissuePath& path = m.tissues[t];
    for (const PathPoint& pp : path.points) {
      if (pp.node < 0) continue;
      Eigen::Vector3d& x = node_start[static_cast<std::size_t>((pp.node - m.n_pose) / 3)];
      for (const Impl::Toucher& tb : m.touchers) {
        const Eigen::Isometry3d& X_WB = model.bodies[static_cast<std::size_t>(tb.body)].X_WB;
        const DistanceField& field = *m.contact->field(tb.body);
        for (int it = 0; it < 20; ++it) {
          const DistanceField::Sample f = field.at(X_WB.inverse() * x);
          if (f.value >= path.node_radius || !(f.gradient.norm() > 0)) break;
          x += (path.node_radius - f.value + 1e-5) * (X_WB.linear() * f.gradient.normalized());
        }
      }
    }
  }
  m.initial_nodes.resize(3 * m.n_nodes);
  for (int k = 0; k < m.n_nodes; ++k) m.initial_nodes.segment<3>(3 * k) = node_start[static_cast<std::size_t>(k)] / kMm;
}

JointEnergy::~JointEnergy() = default;

int JointEnergy::size() const { return impl_->size(); }

int JointEnergy::pose_size() const { return impl_->n_pose; }

std::vector<Eigen::Vector3d> JointEnergy::wrapping_nodes(const State& s) const {
  const Impl& m = *impl_;
  if (s.tissues.size() != m.tissues.size())
    throw InputError("equilibrium: a state of " + std::to_string(s.tissues.size()) + " tissues for " + std::to_string(m.tissues.size()));
  std::vector<Eigen::Vector3d> out;
  for (std::size_t t = 0; t < m.tissues.size(); ++t) {
    if (m.tissues[t].nodes == 0) continue;
    const std::vector<Eigen::Vector3d>& p = s.tissues[t].p_W_nodes;
    if (p.empty()) return {};  // a recording without nodes: parameters() starts them on their initial paths
    if (p.size() != static_cast<std::size_t>(m.tissues[t].nodes))
      throw InputError("equilibrium: tissue '" + m.joint.model.tissues[t].name + "' has " + std::to_string(p.size()) + " recorded nodes for " +
                       std::to_string(m.tissues[t].nodes) + " wrapping ones");
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

std::vector<std::pair<int, int>> JointEnergy::node_blocks() const {
  std::vector<std::pair<int, int>> out;
  for (const Impl::TissuePath& t : impl_->tissues)
    if (t.nodes > 0) out.push_back({t.points[1].node, 3 * t.nodes});
  return out;
}

std::vector<Eigen::Isometry3d> JointEnergy::poses(const Eigen::VectorXd& q) const { return impl_->poses(q); }

Eigen::VectorXd JointEnergy::initial() {
  Impl& m = *impl_;
  m.X_DR_ref = m.X_DR_initial;
  const Joint& j = m.joint;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(size());
  q.tail(3 * m.n_nodes) = m.initial_nodes;
  const Eigen::Isometry3d X_AD = m.X_WA.inverse() * j.model.bodies[static_cast<std::size_t>(j.distal)].X_WB;
  const analysis::JointAngles a = analysis::joint_angles(X_AD.linear() * j.X_DF.linear(), m.side);
  q[0] = a.flexion;
  q[1] = a.valgus;
  q[2] = a.internal;
  q.segment<3>(3) = (X_AD * j.p_D_centre) / kMm;
  return q;
}

Eigen::VectorXd JointEnergy::parameters(const std::vector<Eigen::Isometry3d>& X, const std::vector<Eigen::Vector3d>& nodes_W) const {
  const Impl& m = *impl_;
  const Joint& j = m.joint;
  if (X.size() != static_cast<std::size_t>(m.n_bodies)) throw InputError("equilibrium: " + std::to_string(X.size()) + " poses for " + std::to_string(m.n_bodies) + " bodies");
  if (!nodes_W.empty() && nodes_W.size() != static_cast<std::size_t>(m.n_nodes))
    throw InputError("equilibrium: " + std::to_string(nodes_W.size()) + " node positions for " + std::to_string(m.n_nodes) + " wrapping nodes");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(size());
  q.tail(3 * m.n_nodes) = m.initial_nodes;
  for (std::size_t k = 0; k < nodes_W.size(); ++k) q.segment<3>(m.n_pose + 3 * static_cast<Eigen::Index>(k)) = nodes_W[k] / kMm;
  const Eigen::Isometry3d& X_WD = X[static_cast<std::size_t>(j.distal)];
  const Eigen::Isometry3d X_AD = m.X_WA.inverse() * X_WD;
  const analysis::JointAngles a = analysis::joint_angles(X_AD.linear() * j.X_DF.linear(), m.side);
  q[0] = a.flexion;
  q[1] = a.valgus;
  q[2] = a.internal;
  q.segment<3>(3) = (X_AD * j.p_D_centre) / kMm;
  for (std::size_t k = 1; k < m.moving.size(); ++k) {
    const auto b = static_cast<std::size_t>(m.moving[k]);
    const int o = m.param_of[b];
    const Eigen::Isometry3d X_DR = X_WD.inverse() * X[b];
    const Eigen::Isometry3d& ref = m.X_DR_ref[b];
    const Eigen::AngleAxisd turn(X_DR.linear() * ref.linear().transpose());
    q.segment<3>(o) = turn.angle() * turn.axis();
    const Eigen::Vector3d& c = m.pivot_B[b];
    q.segment<3>(o + 3) = (X_DR.translation() - ref * c + X_DR.linear() * c) / kMm;
  }
  return q;
}

Eigen::VectorXd JointEnergy::recentre(const Eigen::VectorXd& q) {
  Impl& m = *impl_;
  const std::vector<Eigen::Isometry3d> X = m.poses(q);
  Eigen::VectorXd out = q;
  const Eigen::Isometry3d& X_WD = X[static_cast<std::size_t>(m.joint.distal)];
  for (std::size_t k = 1; k < m.moving.size(); ++k) {
    const int b = m.moving[k];
    m.X_DR_ref[static_cast<std::size_t>(b)] = X_WD.inverse() * X[static_cast<std::size_t>(b)];
    out.segment<6>(m.param_of[static_cast<std::size_t>(b)]).setZero();
  }
  return out;
}


JointEnergy::Evaluation JointEnergy::evaluate(const Eigen::VectorXd& q, const EnergyInputs& in, bool with_derivatives) const {
  const Impl& m = *impl_;
  const int n = size();
  Evaluation ev;
  ev.gradient = Eigen::VectorXd::Zero(n);
  ev.hessian = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd& g = ev.gradient;
  Eigen::MatrixXd& H = ev.hessian;
  Impl::Derivatives d;
  std::vector<Mat34> F;
  if (with_derivatives) {
    d = m.derivatives(q);
    F = d.F;
  } else {
    F = m.frames(q);
  }
  auto params_of = [&](int frame) {
    std::vector<int> p;
    if (!with_derivatives || frame < 0) return p;
    for (int i = 0; i < m.n_pose; ++i)
      if (d.depends[static_cast<std::size_t>(frame)][static_cast<std::size_t>(i)]) p.push_back(i);
    return p;
  };
  // A point p fixed in frame f: its first derivatives (3 x #params) and the frame's second
  // derivatives contracted with a force-like vector w: sum_ij w . D2_ij [p; 1].
  auto jacobian = [&](int frame, const std::vector<int>& ps, const Eigen::Vector3d& p) {
    Jac J(3, static_cast<Eigen::Index>(ps.size()));
    for (std::size_t k = 0; k < ps.size(); ++k) J.col(static_cast<Eigen::Index>(k)) = apply(d.D1[static_cast<std::size_t>(frame)][static_cast<std::size_t>(ps[k])], p);
    return J;
  };
  // Adds sum_ij <M, D2_ij> for a frame, where M = sum of w [p; 1]^T over the frame's points.
  auto second_order = [&](int frame, const std::vector<int>& ps, const Mat34& M) {
    for (std::size_t a = 0; a < ps.size(); ++a)
      for (std::size_t b = 0; b < ps.size(); ++b)
        H(ps[a], ps[b]) += (M.array() * d.D2[static_cast<std::size_t>(frame)][static_cast<std::size_t>(ps[a])][static_cast<std::size_t>(ps[b])].array()).sum();
  };

  double energy = 0.0;
  // Gravity and loads: E = -f . x for a constant force f at a point of a body.
  auto constant_force = [&](int body, const Eigen::Vector3d& p, const Eigen::Vector3d& f) {
    const Mat34& X = F[static_cast<std::size_t>(body)];
    energy -= f.dot(apply(X, p));
    if (!with_derivatives) return;
    const std::vector<int> ps = params_of(body);
    const Jac J = jacobian(body, ps, p);
    for (std::size_t k = 0; k < ps.size(); ++k) g[ps[k]] -= f.dot(J.col(static_cast<Eigen::Index>(k)));
    Mat34 M;
    M.leftCols<3>() = -f * p.transpose();
    M.col(3) = -f;
    second_order(body, ps, M);
  };
  for (int b : m.moving) {
    const Body& body = m.joint.model.bodies[static_cast<std::size_t>(b)];
    constant_force(b, body.p_B_com, body.mass_kg * m.joint.model.gravity_W);
  }
  for (const Load& load : in.loads) {
    if (m.param_of[static_cast<std::size_t>(load.body)] < 0) continue;
    constant_force(load.body, load.p_B, load.force_N);
  }

  // Tissues: U(L) = Blankevoort energy + activation x max force x L over the path's length L,
  // straight through the via points or along a wrapping chain's nodes; a chain adds its
  // regularisation (a weak spring on each segment, and equal spacing of the nodes), its nodes'
  // weight and their contact with bone. (The whole chain's length carries the tension: with
  // frictionless nodes the tension is the same in every segment, as in the dynamic model's chain
  // at rest.)
  for (std::size_t t = 0; t < m.tissues.size(); ++t) {
    const Impl::TissuePath& path = m.tissues[t];
    const double active = m.activation_of(t, in) * path.max_force;
    const std::vector<Eigen::Vector3d> x = m.path_points(path, q, F);
    std::vector<Eigen::MatrixXd> Jp;  // straight paths: each point's Jacobian over all parameters
    if (with_derivatives && path.nodes == 0) {
      Jp.resize(x.size());
      for (std::size_t k = 0; k < x.size(); ++k) {
        Jp[k] = Eigen::MatrixXd::Zero(3, n);
        const PathPoint& pp = path.points[k];
        if (pp.body < 0 || m.joint.model.bodies[static_cast<std::size_t>(pp.body)].fixed) continue;
        const std::vector<int> ps = params_of(pp.body);
        const Jac J = jacobian(pp.body, ps, pp.p);
        for (std::size_t c = 0; c < ps.size(); ++c) Jp[k].col(ps[c]) = J.col(static_cast<Eigen::Index>(c));
      }
    }
    // tension u . (d2 x_s - d2 x_{s-1}): the second derivatives of segment s's ends fixed on
    // moving bones.
    auto ends_second_order = [&](std::size_t s, double tension, const Eigen::Vector3d& u) {
      for (int end = 0; end < 2; ++end) {
        const PathPoint& pp = path.points[end ? s : s - 1];
        if (pp.node >= 0 || pp.body < 0 || m.joint.model.bodies[static_cast<std::size_t>(pp.body)].fixed) continue;
        const Eigen::Vector3d w = (end ? 1.0 : -1.0) * tension * u;
        Mat34 M;
        M.leftCols<3>() = w * pp.p.transpose();
        M.col(3) = w;
        second_order(pp.body, params_of(pp.body), M);
      }
    };
    // Segment s at tension dU (a straight path): adds dU d2l/dq2 to H; returns dl/dq.
    auto segment = [&](std::size_t s, double dU) {
      const Eigen::Vector3d r = x[s] - x[s - 1];
      const double l = r.norm();
      Eigen::VectorXd dl = Eigen::VectorXd::Zero(n);
      if (!(l > 0)) return dl;
      const Eigen::Vector3d u = r / l;
      const Eigen::MatrixXd Jr = Jp[s] - Jp[s - 1];
      dl = Jr.transpose() * u;
      if (dU == 0.0) return dl;
      H += dU / l * (Jr.transpose() * (Eigen::Matrix3d::Identity() - u * u.transpose()) * Jr);
      ends_second_order(s, dU, u);
      return dl;
    };
    std::vector<double> l(x.size(), 0.0);
    double L = 0;
    for (std::size_t s = 1; s < x.size(); ++s) L += l[s] = (x[s] - x[s - 1]).norm();
    energy += blankevoort_energy(L, path.slack, path.k_strain, path.toe) + active * L;
    // A chain's regularisation: 1/2 kr l^2 per segment and 1/2 ks (l - L / N)^2 (equal spacing).
    const EquilibriumSettings& es = m.joint.spec.equilibrium;
    const double kr = path.nodes > 0 ? es.wrap_regularisation_N_per_m : 0.0, ks = path.nodes > 0 ? es.wrap_spacing_N_per_m : 0.0;
    const double mean = L / static_cast<double>(x.size() - 1);
    for (std::size_t s = 1; s < x.size(); ++s) energy += 0.5 * kr * l[s] * l[s] + 0.5 * ks * (l[s] - mean) * (l[s] - mean);
    if (with_derivatives && path.nodes == 0) {
      const double dU = blankevoort_tension(L, path.slack, path.k_strain, path.toe) + active;
      const double ddU = blankevoort_stiffness(L, path.slack, path.k_strain, path.toe);
      Eigen::VectorXd dL = Eigen::VectorXd::Zero(n);
      for (std::size_t s = 1; s < x.size(); ++s) dL += segment(s, dU);
      g += dU * dL;
      H += ddU * dL * dL.transpose();
    }
    if (with_derivatives && path.nodes > 0) {
      // A chain's segment depends on a few parameters only (its ends' nodes or bone): each
      // segment's derivatives over those, added into g and H there. Segment s carries the
      // tension dU + kr l_s + ks (l_s - L / N) (the spacing term's derivative in l_s).
      const double dU = blankevoort_tension(L, path.slack, path.k_strain, path.toe) + active;
      const double ddU = blankevoort_stiffness(L, path.slack, path.k_strain, path.toe);
      std::vector<std::vector<int>> cols(x.size());
      std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> J(x.size());
      for (std::size_t k = 0; k < x.size(); ++k) {
        const PathPoint& pp = path.points[k];
        if (pp.node >= 0) {
          cols[k] = {pp.node, pp.node + 1, pp.node + 2};
          J[k] = kMm * Eigen::Matrix3d::Identity();
        } else if (pp.body >= 0 && !m.joint.model.bodies[static_cast<std::size_t>(pp.body)].fixed) {
          cols[k] = params_of(pp.body);
          J[k] = jacobian(pp.body, cols[k], pp.p);
        }
      }
      Eigen::VectorXd dL = Eigen::VectorXd::Zero(n);
      std::vector<int> all;
      for (std::size_t s = 1; s < x.size(); ++s) {
        std::vector<int> c;
        std::set_union(cols[s - 1].begin(), cols[s - 1].end(), cols[s].begin(), cols[s].end(), std::back_inserter(c));
        all.insert(all.end(), c.begin(), c.end());
        const Eigen::Vector3d r = x[s] - x[s - 1];
        if (!(l[s] > 0)) continue;
        const Eigen::Vector3d u = r / l[s];
        Eigen::Matrix<double, 3, Eigen::Dynamic> Jr = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, static_cast<Eigen::Index>(c.size()));
        for (int end = 0; end < 2; ++end) {
          const std::size_t k = end ? s : s - 1;
          for (std::size_t j = 0; j < cols[k].size(); ++j) {
            const auto at = static_cast<Eigen::Index>(std::lower_bound(c.begin(), c.end(), cols[k][j]) - c.begin());
            Jr.col(at) += (end ? 1.0 : -1.0) * J[k].col(static_cast<Eigen::Index>(j));
          }
        }
        const double tension = dU + kr * l[s] + ks * (l[s] - mean);
        const Eigen::VectorXd dl = Jr.transpose() * u;
        const Eigen::MatrixXd block = tension / l[s] * (Jr.transpose() * (Eigen::Matrix3d::Identity() - u * u.transpose()) * Jr) + (kr + ks) * dl * dl.transpose();
        for (std::size_t a = 0; a < c.size(); ++a) {
          g[c[a]] += tension * dl[static_cast<Eigen::Index>(a)];
          dL[c[a]] += dl[static_cast<Eigen::Index>(a)];
          for (std::size_t b = 0; b < c.size(); ++b) H(c[a], c[b]) += block(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
        }
        ends_second_order(s, tension, u);
      }
      std::sort(all.begin(), all.end());
      all.erase(std::unique(all.begin(), all.end()), all.end());
      const double coupling = ddU - ks / static_cast<double>(x.size() - 1);
      for (int a : all)
        for (int b : all) H(a, b) += coupling * dL[a] * dL[b];
    }
    if (path.nodes == 0) continue;
    for (std::size_t k = 1; k + 1 < x.size(); ++k) {
      const int node = path.points[k].node;
      // Weight, as the dynamic model's nodes have.
      const Eigen::Vector3d weight = path.node_mass * m.joint.model.gravity_W;
      energy -= weight.dot(x[k]);
      if (with_derivatives) g.segment<3>(node) -= kMm * weight;
      // Contact with bone: E = k d^3 / (3 r) at depth d = r - distance (force k d^2 / r).
      const double r = path.node_radius;
      for (const Impl::Toucher& tb : m.touchers) {
        const DistanceField& field = *m.contact->field(tb.body);
        const Mat34& T = F[static_cast<std::size_t>(tb.frame)];
        const Eigen::Vector3d y = apply(T, x[k]);
        if (field.far_above(y, r)) continue;
        const DistanceField::Sample f = field.at(y, r);
        const double depth = r - f.value;
        if (!(depth > 0)) continue;
        const double stiffness = es.node_contact_stiffness_N_per_m;
        energy += stiffness * depth * depth * depth / (3 * r);
        if (!with_derivatives) continue;
        const double P = stiffness * depth * depth / r, K = 2 * stiffness * depth / r;
        const Eigen::Matrix3d R = T.leftCols<3>();
        const std::vector<int> ps = params_of(tb.frame);
        // The distance's derivatives in (the body's pose parameters, the node's 3).
        const int np = static_cast<int>(ps.size());
        Eigen::VectorXd G(np + 3);
        Eigen::MatrixXd Hd = Eigen::MatrixXd::Zero(np + 3, np + 3);
        const Jac J = jacobian(tb.frame, ps, x[k]);
        G.head(np) = (f.gradient.transpose() * J).transpose();
        G.tail<3>() = kMm * R.transpose() * f.gradient;
        Hd.topLeftCorner(np, np) = J.transpose() * f.hessian * J;
        Hd.bottomRightCorner<3, 3>() = kMm * kMm * R.transpose() * f.hessian * R;
        for (int a = 0; a < np; ++a) {
          const Eigen::Vector3d cross = kMm * (J.col(a).transpose() * f.hessian * R).transpose() +
                                        kMm * (d.D1[static_cast<std::size_t>(tb.frame)][static_cast<std::size_t>(ps[static_cast<std::size_t>(a)])].leftCols<3>().transpose() * f.gradient);
          Hd.block<3, 1>(np, a) = cross;
          Hd.block<1, 3>(a, np) = cross.transpose();
        }
        std::vector<int> at(ps);
        for (int c = 0; c < 3; ++c) at.push_back(node + c);
        const Eigen::MatrixXd block = K * G * G.transpose() - P * Hd;
        for (int a = 0; a < np + 3; ++a) {
          g[at[static_cast<std::size_t>(a)]] -= P * G[a];
          for (int b = 0; b < np + 3; ++b) H(at[static_cast<std::size_t>(a)], at[static_cast<std::size_t>(b)]) += block(a, b);
        }
        if (np > 0) {
          // -P grad . d2y of the body's frame
          const Eigen::Vector3d w = -P * f.gradient;
          Mat34 M;
          M.leftCols<3>() = w * x[k].transpose();
          M.col(3) = w;
          second_order(tb.frame, ps, M);
        }
      }
    }
  }

  // Contact: elastic foundation on each sample of a against the surface of b.
  for (std::size_t k = 0; k < m.contact->pairs().size(); ++k) {
    const ContactPair& pr = m.contact->pairs()[k];
    const int frame = m.pair_frame[k];
    const Mat34& T = F[static_cast<std::size_t>(frame)];
    const std::vector<int> ps = params_of(frame);
    Mat34 M = Mat34::Zero();
    const std::vector<ContactSample>& samples = m.contact->samples(pr.a);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const ContactSample& s = samples[i];
      const Eigen::Vector3d y = apply(T, s.p);
      if (m.contact->cannot_touch(k, i, y)) continue;
      const DistanceField::Sample f = m.contact->surface(pr, y);
      m.contact->remember(k, i, y, f.value);
      const double overlap = pr.law.h_m - f.value;
      if (!(overlap > 0)) continue;
      energy += s.area_m2 * pr.law.energy_J_per_m2(overlap);
      if (!with_derivatives) continue;
      const double p = s.area_m2 * pr.law.pressure_Pa(overlap);
      const double k = s.area_m2 * pr.law.stiffness_Pa_per_m(overlap);
      const Jac J = jacobian(frame, ps, s.p);
      const Row gs = f.gradient.transpose() * J;
      // dE/dq = -p grad(s) . dy/dq;  d2E = k (grad . J)^2 - p (J^T hess J + grad . d2y).
      for (std::size_t a = 0; a < ps.size(); ++a) g[ps[a]] -= p * gs[static_cast<Eigen::Index>(a)];
      const Jac HJ = f.hessian * J;
      const Block block = k * gs.transpose() * gs - p * J.transpose() * HJ;
      for (std::size_t a = 0; a < ps.size(); ++a)
        for (std::size_t b = 0; b < ps.size(); ++b) H(ps[a], ps[b]) += block(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
      const Eigen::Vector3d w = -p * f.gradient;
      M.leftCols<3>() += w * s.p.transpose();
      M.col(3) += w;
    }
    if (with_derivatives) second_order(frame, ps, M);
  }

  // The examiner's hold on pronation, and the flexion servo.
  if (in.pronation_stiffness_Nm_per_rad > 0 && m.radius_param() >= 0) {
    const double k = in.pronation_stiffness_Nm_per_rad;
    const double phi = m.pronation(q);
    energy += 0.5 * k * phi * phi;
    if (with_derivatives) {
      // Finite differences in the radius' six parameters (the others do not move it in the
      // forearm frame).
      const int r = m.radius_param();
      const SixDifferences<double> dp = six_differences<double>(q, r, [&](const Eigen::VectorXd& x) { return m.pronation(x); });
      const Eigen::Matrix<double, 6, 1> dphi = Eigen::Map<const Eigen::Matrix<double, 6, 1>>(dp.d1.data());
      g.segment<6>(r) += k * phi * dphi;
      H.block<6, 6>(r, r) += k * dphi * dphi.transpose();
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
          if (dphi[i] != 0.0 && dphi[j] != 0.0) H(r + i, r + j) += k * phi * dp.d2[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    }
  }
  if (!std::isnan(in.servo_target_rad) && in.servo_stiffness_Nm_per_rad > 0) {
    // 1/2 k e^2 up to the torque limit, then linear (the clamped spring's potential).
    const double k = in.servo_stiffness_Nm_per_rad, cap = in.servo_max_torque_Nm / k, e = q[0] - in.servo_target_rad;
    if (std::abs(e) <= cap) {
      energy += 0.5 * k * e * e;
      g[0] += k * e;
      H(0, 0) += with_derivatives ? k : 0.0;
    } else {
      energy += in.servo_max_torque_Nm * (std::abs(e) - 0.5 * cap);
      g[0] += std::copysign(in.servo_max_torque_Nm, e);
    }
  }
  if (in.anchor.size() == n && in.anchor_stiffness.size() == n) {
    const Eigen::VectorXd dq = q - in.anchor;
    energy += 0.5 * dq.dot(in.anchor_stiffness.cwiseProduct(dq));
    g += in.anchor_stiffness.cwiseProduct(dq);
    if (with_derivatives) H.diagonal() += in.anchor_stiffness;
  }
  ev.energy_J = energy;
  if (with_derivatives) H = 0.5 * (H + H.transpose());
  return ev;
}

State JointEnergy::state(const Eigen::VectorXd& q, const EnergyInputs& in, double time_s) const {
  const Impl& m = *impl_;
  State s;
  s.time_s = time_s;
  const std::vector<Eigen::Isometry3d> X = m.poses(q);
  for (const auto& x : X) s.bodies.push_back({x, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  const std::vector<Mat34> F = m.frames(q);
  for (std::size_t t = 0; t < m.tissues.size(); ++t) {
    const Impl::TissuePath& path = m.tissues[t];
    TissueState ts;
    const std::vector<Eigen::Vector3d> x = m.path_points(path, q, F);
    for (std::size_t k = 1; k < x.size(); ++k) ts.length_m += (x[k] - x[k - 1]).norm();
    ts.activation = m.activation_of(t, in);
    ts.tension_N = blankevoort_tension(ts.length_m, path.slack, path.k_strain, path.toe) + ts.activation * path.max_force;
    // A chain's regularising spring adds k x (mean segment length).
    if (path.nodes > 0) ts.tension_N += m.joint.spec.equilibrium.wrap_regularisation_N_per_m * ts.length_m / static_cast<double>(x.size() - 1);
    const Eigen::Vector3d u0 = (x[1] - x[0]).normalized(), u1 = (x[x.size() - 2] - x.back()).normalized();
    ts.f_W_origin = ts.tension_N * u0;
    ts.f_W_insertion = ts.tension_N * u1;
    ts.u_W_insertion = u1;
    for (std::size_t k = 1; k + 1 < x.size(); ++k) ts.p_W_nodes.push_back(x[k]);
    s.tissues.push_back(std::move(ts));
  }
  for (std::size_t k = 0; k < m.contact->pairs().size(); ++k) {
    const ContactPair& pr = m.contact->pairs()[k];
    // b's frame: its bone's, or the world for a bulk cylinder (its surface is in world terms).
    const Mat34& T = F[static_cast<std::size_t>(m.pair_frame[k])];
    const Eigen::Isometry3d X_WB = pr.b >= 0 ? X[static_cast<std::size_t>(pr.b)] : Eigen::Isometry3d::Identity();
    PressureSum sum;
    const std::vector<ContactSample>& samples = m.contact->samples(pr.a);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const ContactSample& smp = samples[i];
      const Eigen::Vector3d y = apply(T, smp.p);
      if (m.contact->cannot_touch(k, i, y)) continue;
      const DistanceField::Sample f = m.contact->surface(pr, y);
      m.contact->remember(k, i, y, f.value);
      const double overlap = pr.law.h_m - f.value;
      if (!(overlap > 0)) continue;
      const double p = smp.area_m2 * pr.law.pressure_Pa(overlap);
      sum.add(X_WB * y, p * (X_WB.linear() * f.gradient), p, overlap);
    }
    s.contacts += sum.touching;
    if (sum.touching > 0) s.body_contacts.push_back(sum.point(pr.a, m.contact->body_of(pr)));
  }
  return s;
}

namespace {
constexpr double kFloorStep = 1e-9;   ///< mm or rad: a Newton step this small places the pose to a nanometre
constexpr double kFloorFactor = 10;   ///< residuals up to this multiple of the tolerances count as rounding there
}  // namespace

SolveResult solve_equilibrium(const JointEnergy& energy, const Eigen::VectorXd& q0, const std::vector<bool>& free, const EnergyInputs& in,
                              const EquilibriumSettings& settings, const std::string& where) {
  const int n = energy.size();
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (free[static_cast<std::size_t>(i)]) idx.push_back(i);
  const int m = static_cast<int>(idx.size());
  SolveResult out{q0, {}, {}};
  Eigen::VectorXd& q = out.q;
  const int n_pose = energy.pose_size();
  auto rotation = [&](int i) { return i < n_pose && i % 6 < 3; };
  // Largest change of a parameter per iteration: 0.1 rad, 1 mm for a bone, 5 mm for a node.
  auto cap = [&](int i) { return rotation(i) ? 0.1 : i < n_pose ? 1.0 : 20.0; };
  // Residuals: translation and node parameters are millimetres, so dE/dq is in mN; rotations give N m.
  auto residuals = [&](const Eigen::VectorXd& g, double& force, double& moment) {
    force = moment = 0;
    for (int k = 0; k < m; ++k) {
      const int i = idx[static_cast<std::size_t>(k)];
      if (rotation(i)) moment = std::max(moment, std::abs(g[i]));
      else force = std::max(force, std::abs(g[i]) / kMm);
    }
  };
  // The free parameters by block: the bones' pose, then each wrapping chain's nodes (positions in g).
  std::vector<int> pose_at;
  std::vector<std::vector<int>> chain_at;
  for (const auto& [first, count] : energy.node_blocks()) {
    chain_at.emplace_back();
    for (int k = 0; k < m; ++k)
      if (idx[static_cast<std::size_t>(k)] >= first && idx[static_cast<std::size_t>(k)] < first + count) chain_at.back().push_back(k);
    if (chain_at.back().empty()) chain_at.pop_back();
  }
  for (int k = 0; k < m; ++k)
    if (idx[static_cast<std::size_t>(k)] < n_pose) pose_at.push_back(k);
  auto sub = [](const Eigen::MatrixXd& A, const std::vector<int>& r, const std::vector<int>& c) {
    Eigen::MatrixXd out(static_cast<Eigen::Index>(r.size()), static_cast<Eigen::Index>(c.size()));
    for (std::size_t i = 0; i < r.size(); ++i)
      for (std::size_t j = 0; j < c.size(); ++j) out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = A(r[i], c[j]);
    return out;
  };
  auto part = [](const Eigen::VectorXd& v, const std::vector<int>& r) {
    Eigen::VectorXd out(static_cast<Eigen::Index>(r.size()));
    for (std::size_t i = 0; i < r.size(); ++i) out[static_cast<Eigen::Index>(i)] = v[r[i]];
    return out;
  };
  // The evaluation at the accepted trial when the line search already took its derivatives.
  std::optional<JointEnergy::Evaluation> known;
  // Whether the last Newton step moved no parameter by more than kFloorStep (see below).
  bool floor_step = false;
  for (int it = 0;; ++it) {
    JointEnergy::Evaluation ev = known ? std::move(*known) : energy.evaluate(q, in, true);
    known.reset();
    Eigen::VectorXd g(m);
    Eigen::MatrixXd H(m, m);
    for (int a = 0; a < m; ++a) {
      g[a] = ev.gradient[idx[static_cast<std::size_t>(a)]];
      for (int b = 0; b < m; ++b) H(a, b) = ev.hessian(idx[static_cast<std::size_t>(a)], idx[static_cast<std::size_t>(b)]);
    }
    // Newton step on the Hessian made positive definite (eigenvalues by their magnitude). With
    // wrapping chains their nodes are eliminated first, chain by chain (nodes of different
    // chains do not interact): the Schur complement S on the bones' parameters is their
    // stiffness with the chains relaxed, and its smallest eigenvalue is the one reported.
    // Chains have soft modes (a node sliding along a slack chain), so there the step is kept
    // within 0.1 rad and 1 mm by a shift mu of the whole matrix (Levenberg), not by scaling.
    double smallest = 0;
    // The bones' stiffness S (the Hessian itself without chains) by its eigenvalues, ascending,
    // and eigenvectors, as the undamped Newton step found them: the continuation's tangent
    // below uses them again.
    Eigen::VectorXd stiff_lambda;
    Eigen::MatrixXd stiff_V;
    Eigen::VectorXd step = Eigen::VectorXd::Zero(m);
    const Eigen::VectorXd gq = part(g, pose_at);
    const Eigen::MatrixXd Hqq = sub(H, pose_at, pose_at);
    struct Chain {
      Eigen::MatrixXd V, Htq;
      Eigen::VectorXd lambda, gt;
    };
    std::vector<Chain> chains(chain_at.size());
    double top = 1e-12;
    for (std::size_t c = 0; c < chain_at.size(); ++c) {
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sub(H, chain_at[c], chain_at[c]));
      chains[c] = {eig.eigenvectors(), sub(H, chain_at[c], pose_at), eig.eigenvalues(), part(g, chain_at[c])};
      top = std::max(top, chains[c].lambda.cwiseAbs().maxCoeff());
    }
    auto newton = [&](double mu) {
      Eigen::MatrixXd S = Hqq;
      S.diagonal().array() += mu;
      Eigen::VectorXd r = gq;
      std::vector<Eigen::MatrixXd> X(chains.size());
      std::vector<Eigen::VectorXd> y(chains.size());
      for (std::size_t c = 0; c < chains.size(); ++c) {
        const Chain& ch = chains[c];
        Eigen::VectorXd inv(ch.lambda.size());
        for (Eigen::Index k = 0; k < inv.size(); ++k) inv[k] = 1.0 / (std::max(std::abs(ch.lambda[k]), 1e-9 * top) + mu);
        const Eigen::MatrixXd Hinv = ch.V * inv.asDiagonal() * ch.V.transpose();
        X[c] = Hinv * ch.Htq;
        y[c] = Hinv * ch.gt;
        S -= ch.Htq.transpose() * X[c];
        r -= ch.Htq.transpose() * y[c];
      }
      Eigen::VectorXd dq = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(pose_at.size()));
      if (!pose_at.empty()) {
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(chains.empty() ? S : Eigen::MatrixXd(0.5 * (S + S.transpose())));
        const Eigen::VectorXd lambda = eig.eigenvalues();
        const double big = std::max(1e-12, lambda.cwiseAbs().maxCoeff());
        const Eigen::MatrixXd& V = eig.eigenvectors();
        if (mu == 0.0) {
          smallest = lambda[0];
          stiff_lambda = lambda;
          stiff_V = V;
        }
        const Eigen::VectorXd rv = V.transpose() * r;
        for (Eigen::Index k = 0; k < lambda.size(); ++k) dq -= V.col(k) * rv[k] / std::max(std::abs(lambda[k]), 1e-9 * big);
      } else if (mu == 0.0) {
        smallest = chains.empty() ? 0.0 : std::numeric_limits<double>::infinity();
        for (const Chain& ch : chains) smallest = std::min(smallest, ch.lambda[0]);
      }
      Eigen::VectorXd out = Eigen::VectorXd::Zero(m);
      for (std::size_t k = 0; k < pose_at.size(); ++k) out[pose_at[k]] = dq[static_cast<Eigen::Index>(k)];
      for (std::size_t c = 0; c < chains.size(); ++c) {
        const Eigen::VectorXd dx = -(y[c] + X[c] * dq);
        for (std::size_t k = 0; k < chain_at[c].size(); ++k) out[chain_at[c][k]] = dx[static_cast<Eigen::Index>(k)];
      }
      return out;
    };
    // How far the step overshoots 0.1 rad / 1 mm (<= 1: within).
    auto overshoot = [&](const Eigen::VectorXd& st) {
      double worst = 0;
      for (int k = 0; k < m; ++k) worst = std::max(worst, std::abs(st[k]) / cap(idx[static_cast<std::size_t>(k)]));
      return worst;
    };
    step = newton(0.0);
    if (!chains.empty())
      for (double mu = 1e-9 * top; overshoot(step) > 1.0 && mu < 1e3 * top; mu *= 4) step = newton(mu);
    double force = 0, moment = 0;
    residuals(ev.gradient, force, moment);
    out.report = {it, force, moment, m > 0 ? smallest : 0.0};
    if (!std::isfinite(ev.energy_J) || !g.allFinite()) {
      throw ProcessError("equilibrium " + where + ": the energy is not finite (a bone left the contact fields or a tissue's path collapsed)");
    }
    // At the rounding floor: two Newton steps in a row that move no parameter by more than
    // kFloorStep (mm, rad) place the pose to a nanometre, and where the residual still lies
    // above the tolerances but within kFloorFactor of them it is the rounding of the contact
    // fields' gradients, which no step reduces (the line search then only takes steps that
    // change nothing). Such a pose is solved; its residual is recorded with it (residual_N,
    // residual_Nm). A pose that converges takes one such step at most, so this changes none.
    const bool tiny = m > 0 && step.cwiseAbs().maxCoeff() <= kFloorStep;
    const bool at_floor = tiny && floor_step && force <= kFloorFactor * settings.force_tolerance_N && moment <= kFloorFactor * settings.moment_tolerance_Nm;
    floor_step = tiny;
    if ((force <= settings.force_tolerance_N && moment <= settings.moment_tolerance_Nm) || m == 0 || at_floor) {
      // The servo's spring, 1/2 k (q_0 - target)^2, is the only term that depends on its target:
      // H dq/d(target) = k e_0 at the solution.
      const bool servo = !std::isnan(in.servo_target_rad) && in.servo_stiffness_Nm_per_rad > 0 &&
                         std::abs(q[0] - in.servo_target_rad) * in.servo_stiffness_Nm_per_rad <= in.servo_max_torque_Nm;
      // Flat modes (eigenvalues below 1e-12 of the largest: 5.5e-22 for the ideal hinge's spool
      // sliding along its groove, against 3e-8 and more on the sample elbow) are left out: along
      // a flat valley the tangent is rounding over a vanishing eigenvalue, and a start far along
      // it would settle elsewhere on the valley.
      // (Without chains every free parameter is a bone's, in order: S is H.)
      if (servo && chain_at.empty() && m > 0 && idx[0] == 0 && smallest > 0) {
        const Eigen::VectorXd along = in.servo_stiffness_Nm_per_rad * stiff_V.row(0).transpose();  // V^T k e_0
        Eigen::VectorXd x = Eigen::VectorXd::Zero(m);
        for (Eigen::Index k = 0; k < stiff_lambda.size(); ++k)
          if (stiff_lambda[k] > 1e-12 * stiff_lambda[stiff_lambda.size() - 1]) x += stiff_V.col(k) * (along[k] / stiff_lambda[k]);
        if (x.allFinite()) {
          out.tangent = Eigen::VectorXd::Zero(n);
          for (int k = 0; k < m; ++k) out.tangent[idx[static_cast<std::size_t>(k)]] = x[k];
        }
      }
      return out;
    }
    if (it >= settings.max_iterations) {
      std::ostringstream msg;
      msg << "equilibrium " << where << " not found in " << it << " Newton iterations: residual force " << force << " N, moment " << moment
          << " N m (tolerances " << settings.force_tolerance_N << " N, " << settings.moment_tolerance_Nm
          << " N m); the pose may have no stable equilibrium under these loads (add tissue, or a pronation hold)";
      throw ProcessError(msg.str());
    }
    // At most 0.1 rad or 1 mm per iteration.
    double scale = 1.0;
    for (int k = 0; k < m; ++k) scale = std::min(scale, cap(idx[static_cast<std::size_t>(k)]) / std::max(1e-300, std::abs(step[k])));
    step *= scale;
    const double slope = g.dot(step);
    // The full step when it lowers the energy or, where the energy's change is below its
    // rounding (near the solution), the residual; else backtracking on the energy.
    auto moved = [&](double t) {
      Eigen::VectorXd x = q;
      for (int k = 0; k < m; ++k) x[idx[static_cast<std::size_t>(k)]] += t * step[k];
      return x;
    };
    auto worst = [&](double f, double mo) { return std::max(f / settings.force_tolerance_N, mo / settings.moment_tolerance_Nm); };
    Eigen::VectorXd trial = moved(1.0);
    const double e1 = energy.evaluate(trial, in, false).energy_J;
    bool accepted = e1 <= ev.energy_J + 1e-4 * slope;
    if (!accepted && std::abs(e1 - ev.energy_J) <= 1e-11 * (std::abs(ev.energy_J) + 1.0)) {
      double f2 = 0, m2 = 0;
      JointEnergy::Evaluation at_trial = energy.evaluate(trial, in, true);
      residuals(at_trial.gradient, f2, m2);
      accepted = worst(f2, m2) < worst(force, moment);
      if (accepted) known = std::move(at_trial);
    }
    for (double t = 0.5; !accepted && t > 1e-12; t *= 0.5) {
      trial = moved(t);
      accepted = energy.evaluate(trial, in, false).energy_J <= ev.energy_J + 1e-4 * t * slope;
    }
    if (!accepted) {
      std::ostringstream msg;
      msg << "equilibrium " << where << ": no descent step at residual force " << force << " N, moment " << moment << " N m";
      throw ProcessError(msg.str());
    }
    q = trial;
  }
}

namespace {

// The recorded runs of the equilibrium model: a pose per frame, continued from the last.
class Sweeper {
 public:
  Sweeper(const Joint& joint, JointEnergy& energy, Run& run) : joint_(joint), energy_(energy), run_(run) {
    for (const auto& b : joint.model.bodies) run_.recording.body_names.push_back(b.name);
    for (const auto& t : joint.model.tissues) run_.recording.tissue_names.push_back(t.name);
    q_ = energy_.initial();
    free_.assign(static_cast<std::size_t>(energy_.size()), true);
    relax_chains();
  }


  // Solves with the servo pulling towards `target` (none when target is NaN) and records at
  // `time`. The servo is the dynamic model's at rest: a torsion spring of the protocol's
  // stiffness on the flexion angle, its torque clamped at max_torque; the torque it exerts is
  // what the recording's servo_torque_Nm holds.
  void pose(EnergyInputs in, double target, double time, bool record = true) {
    std::ostringstream where;
    where << "in run '" << run_.name << "' at t = " << time << " s";
    const ServoSettings& servo = joint_.spec.passive.servo;
    in.servo_target_rad = target;
    in.servo_stiffness_Nm_per_rad = servo.stiffness_Nm_per_rad;
    in.servo_max_torque_Nm = servo.max_torque_Nm;
    if (!std::isnan(target)) predict(target);
    solve(in, where.str());
    double torque = 0.0;
    if (!std::isnan(target)) {
      torque = std::clamp(servo.stiffness_Nm_per_rad * (target - q_[0]), -servo.max_torque_Nm, servo.max_torque_Nm);
      if (target != last_target_) {
        held_ = previous_;
        held_target_ = last_target_;
      }
      previous_ = q_;
      last_target_ = target;
    }
    check_reduced(time);
    if (record) keep(in, time, torque, target, last_);
  }
  double flexion() const { return q_[0]; }

  // Central differences over the recorded poses: the velocities the analysis' velocity method reads.
  void finish() {
    auto& f = run_.recording.frames;
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::size_t lo = i == 0 ? 0 : i - 1, hi = std::min(i + 1, f.size() - 1);
      const double span = f[hi].time_s - f[lo].time_s;
      if (!(span > 0)) continue;
      for (std::size_t b = 0; b < f[i].bodies.size(); ++b) {
        const Eigen::Vector3d com = joint_.model.bodies[b].p_B_com;
        f[i].bodies[b].v_W_com = (f[hi].bodies[b].X_WB * com - f[lo].bodies[b].X_WB * com) / span;
        const Eigen::AngleAxisd turn(f[hi].bodies[b].X_WB.linear() * f[lo].bodies[b].X_WB.linear().transpose());
        f[i].bodies[b].w_W = turn.axis() * (turn.angle() / span);
      }
    }
    if (f.size() > 1) run_.recording.time_step_s = (f.back().time_s - f.front().time_s) / static_cast<double>(f.size() - 1);
  }

 private:
  // Continuation's predictor: along the tangent at the last target's pose when the solve gave
  // one (solve_equilibrium) and the move is no more than twice the target's change in every
  // angle and 20 mm per rad of it in every position (a long tangent means a soft mode, where a
  // start far out would only cost iterations). Else the distal bone's parameters extrapolated
  // along the secant of the poses at the last two targets (the other bones follow it, being
  // relative to it), and the wrapping chains' nodes along theirs.
  void predict(double target) {
    // (A tangent is only there when the last solve had the servo acting: at last_target_.)
    if (tangent_.size() == q_.size()) {
      const Eigen::VectorXd move = (target - last_target_) * tangent_;
      bool within = move.allFinite();
      const double turn = std::abs(target - last_target_);
      for (int i = 0; i < energy_.pose_size() && within; ++i) within = std::abs(move[i]) <= (i % 6 < 3 ? 2.0 : 20.0) * turn;
      if (within) {
        q_ = previous_ + move;
        return;
      }
    }
    if (std::isnan(held_target_) || std::isnan(last_target_) || last_target_ == held_target_) return;
    const double ratio = (target - last_target_) / (last_target_ - held_target_);
    if (!(ratio > 0 && ratio <= 2)) return;
    q_.segment<6>(0) = previous_.segment<6>(0) + ratio * (previous_.segment<6>(0) - held_.segment<6>(0));
    // Wrapping chains' nodes (world positions) along their own secant.
    const int nodes = energy_.size() - energy_.pose_size();
    q_.tail(nodes) = previous_.tail(nodes) + ratio * (previous_.tail(nodes) - held_.tail(nodes));
  }
  // The wrapping chains start on their initial paths (origin, via points, insertion), which may
  // run through bone: first their nodes alone come to rest with the bones held at the spec's
  // pose, as the dynamic model's chains settle before its bones have moved far.
  void relax_chains() {
    if (energy_.node_blocks().empty()) return;
    std::vector<bool> nodes(free_.size(), false);
    for (const auto& [first, count] : energy_.node_blocks())
      for (int k = 0; k < count; ++k) nodes[static_cast<std::size_t>(first + k)] = true;
    EnergyInputs in;
    q_ = solve_equilibrium(energy_, q_, nodes, in, joint_.spec.equilibrium, "in run '" + run_.name + "' relaxing the tissue chains at the initial pose").q;
  }
  void solve(const EnergyInputs& in, const std::string& where) {
    if (!solved_ && !energy_.node_blocks().empty()) {
      // The first pose of a run with wrapping chains: the bones come to rest on the relaxed
      // chains first (a start for the whole solve, which frees the chains again).
      std::vector<bool> bones(free_.size(), false);
      for (int i = 0; i < energy_.pose_size(); ++i) bones[static_cast<std::size_t>(i)] = free_[static_cast<std::size_t>(i)];
      q_ = energy_.recentre(solve_equilibrium(energy_, q_, bones, in, joint_.spec.equilibrium, where + " (bones on the relaxed chains)").q);
    }
    if (!solved_) first_pose_homotopy(in, where);
    solved_ = true;
    SolveResult r = solve_equilibrium(energy_, q_, free_, in, joint_.spec.equilibrium, where);
    q_ = energy_.recentre(r.q);
    last_ = r.report;
    // (Taken at r.q; the recentred parameters differ from those by the bones' small rotation
    // vectors, which is what a predictor can afford.)
    tangent_ = std::move(r.tangent);
  }
  // The first pose from the start by continuation: the equilibrium with a spring on every
  // parameter towards the start, of stiffness lambda |H_ii| at the start, for lambda = 10, 1,
  // ..., 1e-4, each solve from the last. A damped Newton run straight from the start takes steps
  // whose lengths (capped, halved by backtracking) jump with the start, and it can land in either
  // of two nearby minima for starts micrometres apart; the continuation's path moves with the
  // start (docs/optimize.md, "Two equilibria near extension").
  void first_pose_homotopy(const EnergyInputs& in, const std::string& where) {
    const JointEnergy::Evaluation e0 = energy_.evaluate(q_, in, true);
    Eigen::VectorXd k = e0.hessian.diagonal().cwiseAbs();
    const double top = k.maxCoeff();
    if (!(top > 0) || !std::isfinite(top)) return;
    k = k.cwiseMax(1e-6 * top);
    EnergyInputs anchored = in;
    anchored.anchor = q_;
    for (double lambda = 10.0; lambda >= 1e-4 * 0.999; lambda *= 0.1) {
      anchored.anchor_stiffness = lambda * k;
      q_ = solve_equilibrium(energy_, q_, free_, anchored, joint_.spec.equilibrium, where + " (continuation from the start)").q;
    }
  }
  void keep(const EnergyInputs& in, double time, double torque, double target, const RunSolve& solve) {
    run_.recording.frames.push_back(energy_.state(q_, in, time));
    run_.servo_torque_Nm.push_back(torque);
    run_.servo_target_rad.push_back(target);
    run_.solves.push_back(solve);
  }
  void check_reduced(double time) const {
    const std::vector<Eigen::Isometry3d> X = energy_.poses(q_);
    const double d = centre_displacement_m(joint_, X[static_cast<std::size_t>(joint_.proximal)], X[static_cast<std::size_t>(joint_.distal)]);
    if (d > joint_.spec.anatomy.roles.max_displacement_m) {
      std::ostringstream msg;
      msg << "the joint dislocated at t = " << time << " s (run '" << run_.name << "', equilibrium model): bone '" << joint_.spec.anatomy.roles.distal << "' moved "
          << d * 1e3 << " mm from '" << joint_.spec.anatomy.roles.proximal << "' (limit joint.max_displacement_mm = " << joint_.spec.anatomy.roles.max_displacement_m * 1e3
          << ")";
      throw ProcessError(msg.str());
    }
  }

  const Joint& joint_;
  JointEnergy& energy_;
  Run& run_;
  Eigen::VectorXd q_;
  std::vector<bool> free_;
  bool solved_ = false;
  RunSolve last_;
  Eigen::VectorXd previous_, held_;  // the poses at the last two servo targets
  double last_target_ = kNaN, held_target_ = kNaN;
  Eigen::VectorXd tangent_;          // the last solve's tangent (empty: none)
};

// Settle at the initial flexion, then the passive sweep: up to max at the protocol's speed, hold,
// down to min, hold; one pose every flexion step.
void sweep(const Joint& joint, JointEnergy& energy, Run& run, ScopedStep& step, double done, double share) {
  const JointSpec& spec = joint.spec;
  const PassiveSettings& p = spec.passive;
  Sweeper s(joint, energy, run);
  EnergyInputs in;
  in.pronation_stiffness_Nm_per_rad = p.pronation.stiffness_Nm_per_rad;
  if (!(p.servo.stiffness_Nm_per_rad > 0) || !(p.servo.max_torque_Nm > 0))
    throw InputError("protocols.flexion_passive: the equilibrium model's sweep needs servo_stiffness_Nm_per_deg and max_torque_Nm > 0 (the servo is what turns the joint)");
  // The settled pose is the first frame (at t = 0) and the last of settling: the spec's initial
  // pose itself, unsolved, is no state of the joint (its cartilage may start compressed).
  const double start = s.flexion();
  const double settle = spec.settle.duration_s;
  s.pose(in, start, 0.0);
  if (settle > 0) s.pose(in, start, settle);
  run.settle_end_s = settle;
  double t = settle;
  if (run.load_N != 0.0) {
    // The load comes on over the ramp, solved in quarters (continuation in the load).
    const Load full = laxity_load(joint, run.load_N);
    for (int k = 1; k <= 4; ++k) {
      Load part = full;
      part.force_N *= k / 4.0;
      in.loads = {part};
      s.pose(in, start, t + spec.laxity.ramp_s * k / 4.0, k == 4);
    }
    t += spec.laxity.ramp_s;
  }
  const double dstep = spec.equilibrium.flexion_step_rad;
  if (!(dstep > 0)) throw InputError("equilibrium.flexion_step_deg: must be positive");
  const int up = std::max(1, static_cast<int>(std::ceil((p.max_flexion_rad - start) / dstep)));
  const int down = std::max(1, static_cast<int>(std::ceil((p.max_flexion_rad - p.min_flexion_rad) / dstep)));
  const int total = up + down;
  for (int k = 1; k <= up; ++k) {
    const double target = start + (p.max_flexion_rad - start) * k / up;
    t += std::abs(p.max_flexion_rad - start) / up / p.speed_rad_per_s;
    s.pose(in, target, t);
    step.update(done + share * k / total);
  }
  if (p.hold_s > 0) s.pose(in, p.max_flexion_rad, t += p.hold_s);
  for (int k = 1; k <= down; ++k) {
    const double target = p.max_flexion_rad - (p.max_flexion_rad - p.min_flexion_rad) * k / down;
    t += (p.max_flexion_rad - p.min_flexion_rad) / down / p.speed_rad_per_s;
    s.pose(in, target, t);
    step.update(done + share * (up + k) / total);
  }
  if (p.hold_s > 0) s.pose(in, p.min_flexion_rad, t += p.hold_s);
  s.finish();
}

}  // namespace

std::vector<Run> run_protocol_equilibrium(const Joint& joint, Protocol protocol, Progress& progress) {
  const JointSpec& spec = joint.spec;
  const PassiveSettings& p = spec.passive;
  if (protocol == Protocol::flexion_passive || protocol == Protocol::laxity) {
    if (!(p.speed_rad_per_s > 0)) throw InputError("protocols.flexion_passive.speed_deg_per_s: must be positive");
    if (!(p.max_flexion_rad > p.min_flexion_rad)) throw InputError("protocols.flexion_passive: max_flexion_deg must exceed min_flexion_deg");
  }
  if (!(spec.settle.duration_s >= 0)) throw InputError("protocols.settle.duration_s: must be >= 0");
  auto step = progress.step("equilibrium " + protocol_name(protocol));
  JointEnergy energy(joint);
  std::vector<Run> runs;
  switch (protocol) {
    case Protocol::settle: {
      Run& run = runs.emplace_back();
      run.name = "settle";
      Sweeper s(joint, energy, run);
      EnergyInputs in;
      s.pose(in, kNaN, 0.0);
      if (spec.settle.duration_s > 0) s.pose(in, kNaN, spec.settle.duration_s);
      run.settle_end_s = spec.settle.duration_s;
      s.finish();
      break;
    }
    case Protocol::flexion_passive: {
      Run& run = runs.emplace_back();
      run.name = "flexion";
      sweep(joint, energy, run, step, 0.0, 1.0);
      break;
    }
    case Protocol::laxity: {
      const std::vector<LaxityRun> list = laxity_runs(spec);
      for (std::size_t i = 0; i < list.size(); ++i) {
        Run& run = runs.emplace_back();
        run.name = list[i].name;
        run.load_N = list[i].load_N;
        sweep(joint, energy, run, step, static_cast<double>(i) / list.size(), 1.0 / list.size());
      }
      break;
    }
    case Protocol::flexion_active: {
      // Flexion free; each muscle's activation = tone + its groups' schedules, a pose every
      // 1/50 s (or the output rate, if slower).
      Run& run = runs.emplace_back();
      run.name = "active";
      Sweeper s(joint, energy, run);
      EnergyInputs in;
      in.activation.assign(joint.model.tissues.size(), 0.0);
      auto set_activation = [&](double t) {
        for (std::size_t k = 0; k < joint.model.tissues.size(); ++k) {
          const Tissue& tissue = joint.model.tissues[k];
          if (tissue.kind != TissueKind::muscle) continue;
          in.activation[k] = muscle_activation(spec, tissue.name, t);
        }
      };
      set_activation(0.0);
      s.pose(in, kNaN, 0.0);
      if (spec.settle.duration_s > 0) s.pose(in, kNaN, spec.settle.duration_s);
      run.settle_end_s = spec.settle.duration_s;
      const double rate = std::min(spec.output.rate_hz, 50.0);
      const int frames = std::max(1, static_cast<int>(std::lround(spec.active.duration_s * rate)));
      for (int k = 1; k <= frames; ++k) {
        const double t = spec.active.duration_s * k / frames;
        set_activation(t);
        s.pose(in, kNaN, spec.settle.duration_s + t);
        step.update(static_cast<double>(k) / frames);
      }
      s.finish();
      break;
    }
  }
  return runs;
}

}  // namespace arthro::sim
