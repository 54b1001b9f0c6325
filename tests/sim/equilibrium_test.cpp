// The equilibrium joint model: its contact and ligament laws against their formulas, the
// distance field against the sphere it samples, the energy's derivatives against finite
// differences, an ideal hinge whose axis must stay put, and the poses' independence from mesh
// numbering and from the run (same inputs, same bytes).
#include "sim/equilibrium.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "mesh/signed_distance.h"
#include "sim/articular_contact.h"
#include "sim/contact_law.h"
#include "sim/distance_field.h"
#include "sim/joint_analysis.h"
#include "sim/ligament_law.h"
#include "sim/validation.h"
#include "support/ideal_hinge.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ContactLaw, aggregate_modulus_is_the_confined_compression_modulus) {
  // E = 10 MPa, nu = 0.45: K = 0.55 * 10 / (1.45 * 0.1) MPa.
  EXPECT_NEAR(aggregate_modulus(10e6, 0.45), 0.55 * 10e6 / (1.45 * 0.1), 1e-3);
}

TEST(ContactLaw, equal_layers_give_the_single_layer_formula) {
  const CartilageLayer layer{0.001, 10e6, 0.45};
  const ContactLaw law = contact_law(layer, layer, ContactLawKind::linear);
  EXPECT_DOUBLE_EQ(law.h_m, 0.002);
  EXPECT_NEAR(law.K_Pa, aggregate_modulus(10e6, 0.45), 1e-6 * law.K_Pa);
  EXPECT_NEAR(law.pressure_Pa(0.0002), law.K_Pa * 0.1, 1e-9 * law.K_Pa);
  const ContactLaw nl = contact_law(layer, layer, ContactLawKind::nonlinear);
  EXPECT_NEAR(nl.pressure_Pa(0.0002), -nl.K_Pa * std::log(1 - 0.1), 1e-9 * nl.K_Pa);
}

TEST(ContactLaw, pressure_is_the_derivative_of_the_energy_and_continuous) {
  for (const ContactLawKind kind : {ContactLawKind::linear, ContactLawKind::nonlinear}) {
    const ContactLaw law = contact_law({0.0008, 8e6, 0.4}, {0.0012, 12e6, 0.45}, kind);
    for (const double x : {-0.1, 0.0, 0.05, 0.3, 0.89, 0.9, 0.91, 1.2}) {
      const double d = x * law.h_m, e = 1e-9;
      SCOPED_TRACE(contact_law_name(kind) + " d/h = " + std::to_string(x));
      const double fd = (law.energy_J_per_m2(d + e) - law.energy_J_per_m2(d - e)) / (2 * e);
      EXPECT_NEAR(fd, law.pressure_Pa(d), 1e-6 * law.K_Pa);
      if (x <= 0.0) continue;  // the pressure has a kink where contact starts (the energy is C1 there)
      const double fdk = (law.pressure_Pa(d + e) - law.pressure_Pa(d - e)) / (2 * e);
      EXPECT_NEAR(fdk, law.stiffness_Pa_per_m(d), 1e-4 * law.K_Pa / law.h_m);
    }
    EXPECT_EQ(law.pressure_Pa(-1e-6), 0.0);
  }
}

TEST(ContactLaw, an_incompressible_or_empty_layer_is_refused) {
  EXPECT_THROW(contact_law({0.001, 10e6, 0.5}, {0.001, 10e6, 0.45}, ContactLawKind::linear), InputError);
  EXPECT_THROW(contact_law({0.0, 10e6, 0.45}, {0.001, 10e6, 0.45}, ContactLawKind::linear), InputError);
  EXPECT_THROW(parse_contact_law("hertz", "equilibrium.contact_law"), InputError);
}

TEST(LigamentLaw, blankevoort_curve_toe_then_linear) {
  const double L0 = 0.03, k = 500, et = 0.06;
  EXPECT_EQ(blankevoort_tension(0.9 * L0, L0, k, et), 0.0);
  // Toe: k eps^2 / (2 eps_t); linear beyond: k (eps - eps_t / 2); continuous at eps_t.
  EXPECT_NEAR(blankevoort_tension(1.03 * L0, L0, k, et), k * 0.03 * 0.03 / (2 * et), 1e-9);
  EXPECT_NEAR(blankevoort_tension(1.10 * L0, L0, k, et), k * (0.10 - 0.03), 1e-9);
  EXPECT_NEAR(blankevoort_tension(1.06 * L0 - 1e-12, L0, k, et), blankevoort_tension(1.06 * L0 + 1e-12, L0, k, et), 1e-6);
  // eps_t -> 0 is the linear spring k (L - L0) / L0.
  EXPECT_NEAR(blankevoort_tension(1.05 * L0, L0, k, 0.0), k * 0.05, 1e-9);
}

TEST(LigamentLaw, tension_is_the_derivative_of_the_energy) {
  const double L0 = 0.03, k = 500, et = 0.06;
  for (const double s : {0.99, 1.01, 1.03, 1.059, 1.061, 1.2}) {
    const double L = s * L0, e = 1e-9;
    EXPECT_NEAR((blankevoort_energy(L + e, L0, k, et) - blankevoort_energy(L - e, L0, k, et)) / (2 * e), blankevoort_tension(L, L0, k, et), 1e-5);
    EXPECT_NEAR((blankevoort_tension(L + e, L0, k, et) - blankevoort_tension(L - e, L0, k, et)) / (2 * e), blankevoort_stiffness(L, L0, k, et), 1e-2);
  }
}

TEST(SignedDistance, sign_and_value_on_a_box) {
  const mesh::SignedDistance sd(test::box({0, 0, 0}, {0.01, 0.02, 0.03}));
  EXPECT_NEAR(sd({0.005, 0.01, 0.015}), -0.005, 1e-12);
  EXPECT_NEAR(sd({0.015, 0.01, 0.015}), 0.005, 1e-12);
  // Beyond a corner and an edge: the pseudo-normal of the vertex and edge give the sign.
  EXPECT_NEAR(sd({-0.001, -0.001, -0.001}), std::sqrt(3.0) * 0.001, 1e-12);
  EXPECT_NEAR(sd({-0.001, -0.001, 0.015}), std::sqrt(2.0) * 0.001, 1e-12);
  EXPECT_THROW(mesh::SignedDistance(TriMesh{}), InputError);
  // The nearest point and face with the value, and on their own: one search or two, the same.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.005, 0.01, 0.015), Eigen::Vector3d(0.015, 0.01, 0.015), Eigen::Vector3d(-0.001, -0.001, -0.001)}) {
    mesh::SignedDistance::Nearest with{};
    EXPECT_EQ(sd(p, with), sd(p));
    const mesh::SignedDistance::Nearest alone = sd.nearest(p);
    EXPECT_EQ(with.point, alone.point);
    EXPECT_EQ(with.face, alone.face);
    EXPECT_NEAR((p - with.point).norm(), std::abs(sd(p)), 1e-15);
  }
}

// A sliver folded over on a box's edge (as corefinement leaves along an intersection curve, at the
// scale of rounding): the box's top-front edge split at its middle by a vertex m, joined to the
// edge's ends by a cap triangle (a, c, m) whose angle at m is almost 180 deg, m pushed off the
// edge by 1e-8 m so the cap's normal turns round. m's angle-weighted pseudo-normal then points
// into the box, and a point far beyond the edge would read as inside; the rays do not.
TEST(SignedDistance, a_folded_sliver_does_not_turn_the_sign_round) {
  TriMesh m = mesh::box({0, 0, 0}, {0.01, 0.01, 0.01});
  auto normal = [&](Eigen::Index f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)).transpose(), b = m.V.row(m.F(f, 1)).transpose(), c = m.V.row(m.F(f, 2)).transpose();
    return Eigen::Vector3d((b - a).cross(c - a).normalized());
  };
  // A top-face triangle and the front-face triangle across their shared edge: the top one has
  // it as c -> a, the other as a -> c.
  Eigen::Index across = -1;
  int a = -1, c = -1, x = -1;
  for (Eigen::Index f = 0; f < m.num_faces() && across < 0; ++f) {
    if (normal(f).z() < 0.99) continue;
    for (Eigen::Index g = 0; g < m.num_faces() && across < 0; ++g) {
      if (normal(g).y() > -0.99) continue;
      for (int k = 0; k < 3 && across < 0; ++k)
        for (int l = 0; l < 3; ++l)
          if (m.F(f, k) == m.F(g, (l + 1) % 3) && m.F(f, (k + 1) % 3) == m.F(g, l)) {
            across = g;
            c = m.F(f, k), a = m.F(f, (k + 1) % 3), x = m.F(g, (l + 2) % 3);
            break;
          }
    }
  }
  ASSERT_GE(across, 0);
  const Eigen::Vector3d va = m.V.row(a).transpose(), vc = m.V.row(c).transpose();
  for (const double sign : {1.0, -1.0}) {
    TriMesh folded = m;
    const Eigen::Vector3d mid = 0.5 * (va + vc) + sign * 1e-8 * Eigen::Vector3d(0, -1, -1);
    folded.V.conservativeResize(m.num_vertices() + 1, 3);
    folded.V.row(m.num_vertices()) = mid.transpose();
    const int vm = static_cast<int>(m.num_vertices());
    folded.F.row(across) << vm, c, x;
    folded.F.conservativeResize(m.num_faces() + 2, 3);
    folded.F.row(m.num_faces()) << a, vm, x;
    folded.F.row(m.num_faces() + 1) << a, c, vm;  // the cap
    // Beyond the edge, nearest to m: outside, about 5 mm away.
    const Eigen::Vector3d p = mid + Eigen::Vector3d(0, -0.0035, 0.0035);
    const mesh::SignedDistance sd(folded);
    EXPECT_GT(sd(p), 0.0) << sign;
    Eigen::MatrixX3d P(1, 3);
    P.row(0) = p.transpose();
    EXPECT_GT(sd.values_near(P)[0], 0.0) << sign;
    // Points inside and outside elsewhere keep their signs.
    EXPECT_LT(sd(Eigen::Vector3d(0.005, 0.001, 0.009)), 0.0);
    EXPECT_GT(sd(Eigen::Vector3d(0.005, -0.001, 0.011)), 0.0);
  }
}

// values_near (a cluster's faces searched directly: how a distance field fills a brick) gives
// the values of the tree's queries, inside, outside and across edges, up to rounding.
TEST(SignedDistance, clustered_queries_give_the_same_values) {
  const mesh::SignedDistance sd(test::cylinder(0.010, 0.020, 64, 5));
  Eigen::MatrixX3d points(4 * 4 * 4 * 3, 3);
  int n = 0;
  for (const Eigen::Vector3d& origin : {Eigen::Vector3d(0.0085, -0.001, 0.0), Eigen::Vector3d(0.009, 0.0, 0.0085), Eigen::Vector3d(-0.002, 0.0, -0.001)})
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) points.row(n++) = (origin + 0.0005 * Eigen::Vector3d(i, j, k)).transpose();
  const std::vector<double> seeded = sd.values_near(points), plain = sd.values(points);
  ASSERT_EQ(seeded.size(), plain.size());
  for (std::size_t i = 0; i < plain.size(); ++i) EXPECT_NEAR(seeded[i], plain[i], 1e-15) << "point " << i;
  // Bricks anywhere from deep inside to 8 mm outside, on a surface with edges and a coarse one.
  for (const TriMesh& mesh : {test::cylinder(0.010, 0.020, 64, 5), test::sphere(0.01, 2)}) {
    const mesh::SignedDistance field(mesh);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.02, 0.02);
    for (int b = 0; b < 60; ++b) {
      const Eigen::Vector3d origin(u(rng), u(rng), u(rng));
      Eigen::MatrixX3d brick(64, 3);
      int k = 0;
      for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y)
          for (int x = 0; x < 4; ++x) brick.row(k++) = (origin + 0.0005 * Eigen::Vector3d(x, y, z)).transpose();
      const std::vector<double> a = field.values_near(brick), b_ = field.values(brick);
      for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b_[i], 1e-15) << "brick " << b << " point " << i;
    }
  }
}

TEST(DistanceField, matches_a_sphere_and_its_derivatives_are_exact) {
  const double R = 0.01;
  auto sd = std::make_shared<const mesh::SignedDistance>(test::sphere(R, 5));
  const DistanceField field(sd, 0.0005, 0.004);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 50; ++k) {
    Eigen::Vector3d dir(u(rng), u(rng), u(rng));
    dir.normalize();
    const Eigen::Vector3d p = (R + 0.002 * u(rng)) * dir;
    const DistanceField::Sample s = field.at(p);
    // The faceted sphere (level 5) lies within 0.02 mm of the true one; the B-spline adds
    // about spacing^2 x curvature / 3.
    EXPECT_NEAR(s.value, p.norm() - R, 5e-5);
    EXPECT_NEAR(s.gradient.dot(dir), 1.0, 0.02);
    const double e = 1e-7;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d da = e * Eigen::Vector3d::Unit(a);
      EXPECT_NEAR((field.at(p + da).value - field.at(p - da).value) / (2 * e), s.gradient[a], 1e-6);
      EXPECT_NEAR(((field.at(p + da).gradient - field.at(p - da).gradient) / (2 * e) - s.hessian.col(a)).norm(), 0.0, 1e-3 * (1 + s.hessian.norm()));
    }
  }
  // Far from the surface nothing is computed.
  EXPECT_GT(field.at({0.0, 0.0, 0.05}).value, 0.004);
  EXPECT_LT(field.bricks_computed(), 4000);  // of about 8000 in the grid
}

TEST(BulkSurface, is_the_flat_ended_cylinder_bullet_collides_with_and_its_derivatives_are_exact) {
  // Axis along y from y = 0.1 (from) down to y = 0 (to), radius 0.02 m, centred at x = 0.03.
  const ContactBulk bulk{{0.03, 0.1, 0.0}, {0.03, 0.0, 0.0}, 0.02};
  // Beyond the flat end the distance is the axial one (a capsule would give 0.005 - 0.02 < 0).
  EXPECT_NEAR(bulk_surface(bulk, {0.03, -0.005, 0.0}).value, 0.005, 1e-12);
  EXPECT_NEAR(bulk_surface(bulk, {0.03 + 0.015, -0.005, 0.0}).value, 0.005, 1e-12);
  // Beside the side, beyond the rim, and inside (nearest the side, nearest an end).
  EXPECT_NEAR(bulk_surface(bulk, {0.03, 0.05, 0.025}).value, 0.005, 1e-12);
  EXPECT_NEAR(bulk_surface(bulk, {0.03 + 0.023, -0.004, 0.0}).value, 0.005, 1e-12);
  EXPECT_NEAR(bulk_surface(bulk, {0.03, 0.05, 0.019}).value, -0.001, 1e-12);
  EXPECT_NEAR(bulk_surface(bulk, {0.03, 0.099, 0.005}).value, -0.001, 1e-12);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  int rim = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(0.03 + 0.03 * u(rng), 0.05 + 0.07 * u(rng), 0.03 * u(rng));
    const DistanceField::Sample s = bulk_surface(bulk, p);
    const double rho = std::hypot(p.x() - 0.03, p.z()), beyond = std::abs(p.y() - 0.05) - 0.05;
    const double side = rho - 0.02;
    // Derivatives are checked away from the seams between the regions (the distance is only
    // C1 across them outside and C0 inside).
    if (std::abs(side - beyond) < 2e-4 || (side > 0) != (side > 2e-4) || (beyond > 0) != (beyond > 2e-4)) continue;
    rim += side > 0 && beyond > 0;
    const double e = 1e-7;
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d da = e * Eigen::Vector3d::Unit(a);
      EXPECT_NEAR((bulk_surface(bulk, p + da).value - bulk_surface(bulk, p - da).value) / (2 * e), s.gradient[a], 1e-6) << p.transpose();
      EXPECT_NEAR(((bulk_surface(bulk, p + da).gradient - bulk_surface(bulk, p - da).gradient) / (2 * e) - s.hessian.col(a)).norm(), 0.0,
                  1e-4 * (1 + s.hessian.norm())) << p.transpose();
    }
  }
  EXPECT_GT(rim, 5);  // the rim region was sampled
}

// A spool of radius 10 mm lying in a groove of radius 10.5 mm (cartilage 0.25 mm on each),
// pressed in by gravity: the ideal hinge of tests/sim/joint_test.cpp, equilibrium model.
JointSpec equilibrium_hinge_spec(const test::TempDir& dir, const TriMesh& groove_mesh, const TriMesh& spool_mesh) {
  mesh::write_mesh(dir / "groove.stl", groove_mesh);
  mesh::write_mesh(dir / "spool.stl", spool_mesh);
  JointSpec spec;
  spec.name = "ideal hinge";
  spec.model = JointModel::equilibrium;
  test::set_hinge_bones(spec, dir / "groove.stl", dir / "spool.stl", 0.00025, 0.00025);
  spec.gravity_W = {0, -9.81, 0};
  spec.settle.duration_s = 0.2;
  spec.passive.max_flexion_rad = 90 * kDeg;
  spec.passive.min_flexion_rad = 0.0;
  spec.passive.hold_s = 0.1;
  spec.equilibrium.flexion_step_rad = 2 * kDeg;
  return spec;
}

JointSpec equilibrium_hinge_spec(const test::TempDir& dir) { return equilibrium_hinge_spec(dir, test::trough(0.0105, 0.025, 96, 11), test::cylinder(0.010, 0.020, 128, 9)); }

// Central differences (step 1e-6) of the energy against its gradient, and of the gradient
// against the Hessian, in every parameter.
void expect_derivatives_match_finite_differences(const JointEnergy& energy, const Eigen::VectorXd& q, const EnergyInputs& in) {
  const JointEnergy::Evaluation ev = energy.evaluate(q, in, true);
  for (int i = 0; i < energy.size(); ++i) {
    const double e = 1e-6;
    Eigen::VectorXd a = q, b = q;
    a[i] += e;
    b[i] -= e;
    const double fd = (energy.evaluate(a, in, false).energy_J - energy.evaluate(b, in, false).energy_J) / (2 * e);
    EXPECT_NEAR(fd, ev.gradient[i], 1e-6 * (1 + ev.gradient.cwiseAbs().maxCoeff())) << "parameter " << i;
    const Eigen::VectorXd dg = (energy.evaluate(a, in, true).gradient - energy.evaluate(b, in, true).gradient) / (2 * e);
    EXPECT_LT((dg - ev.hessian.col(i)).norm(), 1e-3 * (1 + ev.hessian.norm())) << "parameter " << i;
  }
}

TEST(JointEnergy, gradient_and_hessian_match_finite_differences) {
  test::TempDir dir;
  Progress progress;
  const Joint joint = build_joint(equilibrium_hinge_spec(dir), progress);
  JointEnergy energy(joint);
  ASSERT_EQ(energy.size(), 6);
  Eigen::VectorXd q = energy.initial();
  q[0] = 0.3;            // flexed
  q[1] = 0.01;           // a little valgus
  q[4] -= 0.05;          // pressed 0.05 mm into the groove
  EnergyInputs in;
  in.loads = {Load{1, {0.5, 0, 2.0}, {0, 0, 0}, {0, -0.2, 0}, LoadFrame::world, {}}};
  const JointEnergy::Evaluation ev = energy.evaluate(q, in, true);
  ASSERT_GT(ev.gradient.norm(), 0);
  expect_derivatives_match_finite_differences(energy, q, in);
}

// The contact skips samples that cannot have come into touch since they were last looked at
// (ArticularContact::cannot_touch): an energy that has seen other poses gives the same bytes as
// a fresh one.
TEST(JointEnergy, remembering_samples_changes_no_value) {
  test::TempDir dir;
  Progress progress;
  const Joint joint = build_joint(equilibrium_hinge_spec(dir), progress);
  JointEnergy seasoned(joint);
  Eigen::VectorXd q = seasoned.initial();
  q[4] -= 0.05;
  EnergyInputs in;
  for (int k = 0; k <= 20; ++k) {
    Eigen::VectorXd x = q;
    x[0] = 0.05 * k;            // flexed step by step, as a sweep does
    x[3] += 0.02 * (k % 3);     // and shifted about
    const JointEnergy::Evaluation a = seasoned.evaluate(x, in, true);
    JointEnergy fresh(joint);
    fresh.initial();
    const JointEnergy::Evaluation b = fresh.evaluate(x, in, true);
    ASSERT_EQ(a.energy_J, b.energy_J) << "step " << k;
    ASSERT_EQ(a.gradient, b.gradient) << "step " << k;
    ASSERT_EQ(a.hessian, b.hessian) << "step " << k;
  }
}


// The hinge with a muscle from the groove over the spool to the spool's far side, wrapping
// (equilibrium.wrap): its nodes are unknowns and press on both bodies.
JointSpec wrapped_hinge_spec(const test::TempDir& dir) {
  JointSpec spec = equilibrium_hinge_spec(dir);
  spec.equilibrium.wrap = true;
  TissueSpec m;
  m.name = "strap";
  m.kind = TissueKind::muscle;
  m.origin = {"groove", {-0.03, 0.004, 0.0}};
  m.insertion = {"spool", {0.0115, -0.004, 0.0}};
  m.via = {{"groove", {-0.005, 0.013, 0.0}}};
  m.stiffness_N_per_m = 200;
  m.reference_strain = 0.02;
  m.segments = 8;
  m.node_radius_m = 0.001;
  m.node_mass_kg = 0.002;
  m.max_isometric_force_N = 100;
  spec.anatomy.tissues = {m};
  spec.muscle_tone = 0.02;
  return spec;
}

TEST(JointEnergy, wrapping_nodes_gradient_and_hessian_match_finite_differences) {
  test::TempDir dir;
  Progress progress;
  const Joint joint = build_joint(wrapped_hinge_spec(dir), progress);
  JointEnergy energy(joint);
  ASSERT_EQ(energy.pose_size(), 6);
  ASSERT_EQ(energy.size(), 6 + 3 * 7);
  ASSERT_EQ(energy.node_blocks(), (std::vector<std::pair<int, int>>{{6, 21}}));
  Eigen::VectorXd q = energy.initial();
  q[0] = 0.3;
  q[1] = 0.01;
  q[4] -= 0.05;
  // Press every node 0.4 mm into the spool's surface (radius 10 mm, nodes 1 mm): each node's
  // distance from the axis to 10.6 mm, so its contact with the moving spool is in the energy.
  const std::vector<Eigen::Isometry3d> X = energy.poses(q);
  const Eigen::Vector3d axis_point = X[1].translation();
  for (int k = 0; k < 7; ++k) {
    Eigen::Vector3d x = q.segment<3>(6 + 3 * k) * 1e-3 - axis_point;
    x.z() = 0.001 * (k - 3);
    x.head<2>() *= 0.0106 / x.head<2>().norm();
    q.segment<3>(6 + 3 * k) = (x + axis_point) * 1e3;
  }
  EnergyInputs in;
  const JointEnergy::Evaluation ev = energy.evaluate(q, in, true);
  // The nodes' contact is in the energy: a stiffer contact changes their forces.
  JointSpec stiffer = wrapped_hinge_spec(dir);
  stiffer.equilibrium.node_contact_stiffness_N_per_m *= 2;
  const Joint joint2 = build_joint(stiffer, progress);
  JointEnergy energy2(joint2);
  EXPECT_GT((energy2.evaluate(q, in, true).gradient - ev.gradient).tail(21).norm(), 1e-3 * ev.gradient.tail(21).norm());
  expect_derivatives_match_finite_differences(energy, q, in);
}

// A tissue's own `wrap` decides over equilibrium.wrap: the strap's nodes are unknowns when it
// says so with the global switch off, and not when it says not with the switch on.
TEST(JointEnergy, a_tissues_own_wrap_decides_whether_its_nodes_are_solved) {
  test::TempDir dir;
  Progress progress;
  JointSpec spec = wrapped_hinge_spec(dir);
  spec.equilibrium.wrap = false;
  {
    const Joint joint = build_joint(spec, progress);
    EXPECT_EQ(JointEnergy(joint).size(), 6);
  }
  spec.anatomy.tissues[0].wrap = true;
  {
    const Joint joint = build_joint(spec, progress);
    const JointEnergy energy(joint);
    EXPECT_EQ(energy.size(), 6 + 3 * 7);
    EXPECT_EQ(energy.node_blocks(), (std::vector<std::pair<int, int>>{{6, 21}}));
  }
  spec.equilibrium.wrap = true;
  spec.anatomy.tissues[0].wrap = false;
  const Joint joint = build_joint(spec, progress);
  EXPECT_EQ(JointEnergy(joint).size(), 6);
}

// The strap wraps the spool over the whole sweep: every node that touches lies on the spool's
// surface plus its radius, the path is no longer than the straight line through the via point
// would be, the sweep is deterministic, and the chain's pull shows in the servo's torque.
TEST(EquilibriumHinge, a_wrapping_muscle_rests_on_the_spool_through_the_sweep) {
  test::TempDir dir;
  Progress progress;
  JointSpec spec = wrapped_hinge_spec(dir);
  spec.passive.max_flexion_rad = 60 * kDeg;
  const Joint joint = build_joint(spec, progress);
  const std::vector<sim::Run> a = run_protocol(joint, Protocol::flexion_passive, progress);
  const std::vector<sim::Run> b = run_protocol(joint, Protocol::flexion_passive, progress);
  ASSERT_EQ(a.size(), 1u);
  ASSERT_FALSE(a[0].recording.frames.empty());
  int touching = 0;
  for (const State& s : a[0].recording.frames) {
    const TissueState& t = s.tissues.at(0);
    ASSERT_EQ(t.p_W_nodes.size(), 7u);
    const Eigen::Vector3d axis = s.bodies[1].X_WB.translation();
    for (const Eigen::Vector3d& x : t.p_W_nodes) {
      const double r = (x - axis).head<2>().norm();
      EXPECT_GT(r, 0.0109 - 1e-4);  // never inside the spool (10 mm) plus the node (1 mm), beyond the contact's give
      if (r < 0.0111) ++touching;
    }
    EXPECT_GT(t.tension_N, 0.0);
  }
  EXPECT_GT(touching, static_cast<int>(a[0].recording.frames.size()));  // more than one node a frame on the spool
  ASSERT_EQ(a[0].recording.frames.size(), b[0].recording.frames.size());
  for (std::size_t i = 0; i < a[0].recording.frames.size(); ++i) {
    EXPECT_EQ(a[0].recording.frames[i].bodies[1].X_WB.matrix(), b[0].recording.frames[i].bodies[1].X_WB.matrix());
    EXPECT_EQ(a[0].recording.frames[i].tissues[0].p_W_nodes, b[0].recording.frames[i].tissues[0].p_W_nodes);
  }
}


TEST(EquilibriumHinge, the_solves_tangent_is_the_slope_of_the_solved_poses) {
  // dq/d(target) from the Hessian against central differences of poses solved at targets
  // +-1e-4 rad around 30 deg (each from the pose at 30 deg).
  test::TempDir dir;
  Progress progress;
  const Joint joint = build_joint(equilibrium_hinge_spec(dir), progress);
  JointEnergy energy(joint);
  const Eigen::VectorXd start = energy.initial();
  const std::vector<bool> free(static_cast<std::size_t>(energy.size()), true);
  EnergyInputs in;
  in.servo_stiffness_Nm_per_rad = joint.spec.passive.servo.stiffness_Nm_per_rad;
  in.servo_max_torque_Nm = joint.spec.passive.servo.max_torque_Nm;
  auto solved = [&](double target, const Eigen::VectorXd& from) {
    in.servo_target_rad = target;
    return solve_equilibrium(energy, from, free, in, joint.spec.equilibrium, "in the tangent test");
  };
  const SolveResult at = solved(30 * kDeg, start);
  ASSERT_EQ(at.tangent.size(), at.q.size()) << "the servo acts and the hinge is stable: a tangent is expected";
  const double h = 1e-4;
  const Eigen::VectorXd slope = (solved(30 * kDeg + h, at.q).q - solved(30 * kDeg - h, at.q).q) / (2 * h);
  EXPECT_GT(at.tangent[0], 0.5);  // the flexion follows its target, less the spring's give
  EXPECT_LT(at.tangent[0], 1.01);
  // Within what the solver's tolerance leaves of a difference over 2e-4 rad.
  for (Eigen::Index i = 0; i < slope.size(); ++i) EXPECT_NEAR(at.tangent[i], slope[i], 1e-3 + 1e-3 * std::abs(slope[i])) << "parameter " << i;
}

TEST(EquilibriumHinge, axis_stays_fixed_and_valgus_varus_stays_zero) {
  test::TempDir dir;
  Progress progress;
  // Finely faceted (256 around) on a 0.25 mm field: what is left of the axis' motion is the
  // facets' and the grid's own wobble (0.016 mm with 96 facets on the 0.5 mm default grid).
  JointSpec spec = equilibrium_hinge_spec(dir, test::trough(0.0105, 0.025, 256, 11), test::cylinder(0.010, 0.020, 256, 9));
  spec.equilibrium.field_spacing_m = 0.25e-3;
  const Joint joint = build_joint(spec, progress);
  const std::vector<sim::Run> runs = run_protocol(joint, Protocol::flexion_passive, progress);
  ASSERT_EQ(runs.size(), 1u);
  ASSERT_EQ(runs[0].solves.size(), runs[0].recording.frames.size());
  for (std::size_t i = 1; i < runs[0].solves.size(); ++i) {
    EXPECT_LE(runs[0].solves[i].residual_N, joint.spec.equilibrium.force_tolerance_N);
    EXPECT_LE(runs[0].solves[i].residual_Nm, joint.spec.equilibrium.moment_tolerance_Nm);
  }
  const JointReport r = analyze_joint(joint_meta(joint, Protocol::flexion_passive), runs, AnalysisOptions{});
  EXPECT_GT(r.rom.flexion_rad, 89 * kDeg);
  EXPECT_LT(r.valgus_range_rad, 0.01 * kDeg);
  const analysis::CorPath& helical = r.cor[3];
  ASSERT_GT(helical.points.size(), 10u);
  EXPECT_LT(r.cor_range[3].range_sagittal_m, 1e-5);  // 0.01 mm
  for (const auto& p : helical.points) EXPECT_LT(p.p_A.head<2>().norm(), 1e-4);
  std::printf("equilibrium hinge: helical-axis COR range %.5f mm, valgus-varus range %.5f deg\n", r.cor_range[3].range_sagittal_m * 1e3,
              r.valgus_range_rad / kDeg);
}

// The same surfaces with vertices and faces numbered in another order.
TriMesh renumbered(const TriMesh& m, unsigned seed) {
  std::vector<int> perm(static_cast<std::size_t>(m.num_vertices()));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(seed);
  std::shuffle(perm.begin(), perm.end(), rng);
  TriMesh out;
  out.V.resize(m.num_vertices(), 3);
  for (Eigen::Index v = 0; v < m.num_vertices(); ++v) out.V.row(perm[static_cast<std::size_t>(v)]) = m.V.row(v);
  std::vector<Eigen::Index> faces(static_cast<std::size_t>(m.num_faces()));
  std::iota(faces.begin(), faces.end(), 0);
  std::shuffle(faces.begin(), faces.end(), rng);
  out.F.resize(m.num_faces(), 3);
  for (Eigen::Index f = 0; f < m.num_faces(); ++f) {
    const Eigen::Index src = faces[static_cast<std::size_t>(f)];
    const int r = static_cast<int>(f % 3);  // rotate the corners, orientation kept
    for (int k = 0; k < 3; ++k) out.F(f, k) = perm[static_cast<std::size_t>(m.F(src, (k + r) % 3))];
  }
  return out;
}

TEST(EquilibriumHinge, renumbered_meshes_give_the_same_poses) {
  test::TempDir a, b;
  const TriMesh groove = test::trough(0.0105, 0.025, 96, 11), spool = test::cylinder(0.010, 0.020, 128, 9);
  JointSpec sa = equilibrium_hinge_spec(a, groove, spool), sb = equilibrium_hinge_spec(b, renumbered(groove, 1), renumbered(spool, 2));
  for (JointSpec* s : {&sa, &sb}) s->passive.max_flexion_rad = 30 * kDeg;
  Progress progress;
  const std::vector<sim::Run> ra = run_protocol(build_joint(sa, progress), Protocol::flexion_passive, progress);
  const std::vector<sim::Run> rb = run_protocol(build_joint(sb, progress), Protocol::flexion_passive, progress);
  ASSERT_EQ(ra[0].recording.frames.size(), rb[0].recording.frames.size());
  double worst_m = 0, worst_rad = 0;
  for (std::size_t f = 0; f < ra[0].recording.frames.size(); ++f) {
    const Eigen::Isometry3d& x = ra[0].recording.frames[f].bodies[1].X_WB;
    const Eigen::Isometry3d& y = rb[0].recording.frames[f].bodies[1].X_WB;
    worst_m = std::max(worst_m, (x.translation() - y.translation()).norm());
    worst_rad = std::max(worst_rad, Eigen::AngleAxisd(x.linear().transpose() * y.linear()).angle());
  }
  EXPECT_LT(worst_m, 1e-6);
  EXPECT_LT(worst_rad, 1e-6);
}

TEST(EquilibriumHinge, same_spec_gives_identical_recordings) {
  test::TempDir dir;
  JointSpec spec = equilibrium_hinge_spec(dir);
  spec.passive.max_flexion_rad = 20 * kDeg;
  Progress progress;
  const std::vector<sim::Run> a = run_protocol(build_joint(spec, progress), Protocol::flexion_passive, progress);
  const std::vector<sim::Run> b = run_protocol(build_joint(spec, progress), Protocol::flexion_passive, progress);
  ASSERT_EQ(a.size(), 1u);
  for (std::size_t r = 0; r < a.size(); ++r) {
    ASSERT_EQ(a[r].recording.frames.size(), b[r].recording.frames.size());
    for (std::size_t f = 0; f < a[r].recording.frames.size(); ++f) {
      EXPECT_EQ(a[r].recording.frames[f].bodies[1].X_WB.matrix(), b[r].recording.frames[f].bodies[1].X_WB.matrix());
      EXPECT_EQ(a[r].servo_torque_Nm[f], b[r].servo_torque_Nm[f]);
    }
  }
}

// A bone handed in with its derived data (as the optimiser hands in the bones an implant does
// not change): every joint built from it shares one distance field, bricks and all, and solves
// exactly as a joint that builds its own.
TEST(EquilibriumHinge, joints_built_from_a_derived_bone_share_its_field_and_solve_the_same) {
  test::TempDir dir;
  JointSpec plain = equilibrium_hinge_spec(dir);
  plain.passive.max_flexion_rad = 20 * kDeg;
  JointSpec derived = plain;
  BoneSpec& groove = derived.anatomy.bones[0];
  ASSERT_TRUE(groove.fixed);
  const BoneSurfaces surfaces = bone_surfaces(groove, derived.model);
  groove.mesh = surfaces.surface;
  groove.contact_mesh = surfaces.contact;
  groove.derived = std::make_shared<const BoneDerived>(surfaces, derived.model);
  Progress progress;
  const Joint first = build_joint(derived, progress), second = build_joint(derived, progress);
  const ArticularContact a(first), b(second);
  ASSERT_NE(a.field(0), nullptr);
  EXPECT_EQ(a.field(0), b.field(0));
  EXPECT_EQ(first.contact_distance_B[0], groove.derived->contact_distance());
  EXPECT_NE(ArticularContact(build_joint(plain, progress)).field(0), a.field(0));

  const std::vector<sim::Run> own = run_protocol(build_joint(plain, progress), Protocol::flexion_passive, progress);
  for (const Joint* joint : {&first, &second}) {
    const std::vector<sim::Run> shared = run_protocol(*joint, Protocol::flexion_passive, progress);
    ASSERT_EQ(shared[0].recording.frames.size(), own[0].recording.frames.size());
    for (std::size_t f = 0; f < own[0].recording.frames.size(); ++f)
      EXPECT_EQ(shared[0].recording.frames[f].bodies[1].X_WB.matrix(), own[0].recording.frames[f].bodies[1].X_WB.matrix());
  }
  EXPECT_GT(a.field(0)->bricks_computed(), 0);

  // Built for the other model, the bone is read afresh.
  JointSpec dynamic = derived;
  dynamic.model = JointModel::dynamic;
  EXPECT_NE(bone_surfaces(dynamic.anatomy.bones[0], dynamic.model).surface, surfaces.surface);
}

TEST(EquilibriumHinge, a_varus_valgus_load_tilts_the_spool_both_ways) {
  // Gravity holds the spool in its groove and two collateral bands along its axis keep it from
  // sliding out: a 1 N side load 250 mm out tilts it, in opposite directions for valgus and varus.
  test::TempDir dir;
  JointSpec spec = equilibrium_hinge_spec(dir);
  for (const double side : {-1.0, 1.0}) {
    TissueSpec band;
    band.name = side < 0 ? "medial" : "lateral";
    band.origin = {"groove", {0, 0, side * 0.03}};
    band.insertion = {"spool", {0, 0, side * 0.02}};
    band.stiffness_N_per_m = 50e3;
    band.reference_strain = 0.05;
    band.toe_strain = 0.06;
    spec.anatomy.tissues.push_back(band);
  }
  spec.passive.max_flexion_rad = 20 * kDeg;
  spec.laxity.loads_N = {1.0};
  spec.laxity.landmark = "ulnar_styloid";
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  const std::vector<sim::Run> runs = run_protocol(joint, Protocol::laxity, progress);
  AnalysisOptions options;
  options.laxity_report_rad = {5 * kDeg, 12 * kDeg, 50 * kDeg};  // the sweep reaches 20 deg
  const JointReport r = analyze_joint(joint_meta(joint, Protocol::laxity), runs, options);
  ASSERT_EQ(r.laxity.size(), 1u);
  const LaxityCurve& c = r.laxity[0];
  ASSERT_FALSE(c.valgus_rad.empty());
  EXPECT_GT(c.valgus_rad[c.valgus_rad.size() / 2], 0.0);
  EXPECT_LT(c.varus_rad[c.varus_rad.size() / 2], 0.0);
  // Reported at the angles inside the sweep, agreeing with the curve on its 1 deg grid.
  ASSERT_EQ(c.at_angles.size(), 2u);
  for (const LaxityCurve::At& at : c.at_angles) {
    SCOPED_TRACE(at.flexion_rad / kDeg);
    EXPECT_GT(at.valgus_rad, 0.0);
    EXPECT_LT(at.varus_rad, 0.0);
    EXPECT_DOUBLE_EQ(at.mean_rad, 0.5 * (at.valgus_rad - at.varus_rad));
    const double on_grid = analysis::resample(c.flexion, c.valgus_rad, {at.flexion_rad})[0];
    EXPECT_NEAR(at.valgus_rad, on_grid, 0.05 * std::abs(on_grid));
  }
  EXPECT_NEAR(c.at_angles[1].flexion_rad, 12 * kDeg, 1e-12);
}

// The carrying angle is the forearm's valgus at extension: styloids set 10 deg lateral of the
// spool's long axis give a forearm that hinges at 10 deg valgus, and its helical axes stay put.
TEST(EquilibriumHinge, a_forearm_set_in_valgus_has_that_carrying_angle_and_a_still_flexion_axis) {
  test::TempDir dir;
  JointSpec spec = equilibrium_hinge_spec(dir);
  const double lateral = 0.25 * std::tan(10 * kDeg);
  for (auto& [name, p] : spec.anatomy.bones[1].landmarks_B)
    if (name == "ulnar_styloid" || name == "radial_styloid") p.z() += lateral;
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  const std::vector<sim::Run> runs = run_protocol(joint, Protocol::flexion_passive, progress);
  const JointReport r = analyze_joint(joint_meta(joint, Protocol::flexion_passive), runs, AnalysisOptions{});
  EXPECT_NEAR(r.carrying_angle_rad, 10 * kDeg, 0.2 * kDeg);
  EXPECT_GT(r.flexion_axis.axes, 20);
  EXPECT_LT(r.flexion_axis.rotation_rad, 0.1 * kDeg);
  EXPECT_LT(r.flexion_axis.translation_m, 1e-4);
}

TEST(EquilibriumHinge, a_fixed_distal_bone_is_refused) {
  test::TempDir dir;
  JointSpec spec = equilibrium_hinge_spec(dir);
  Progress progress;
  Joint joint = build_joint(spec, progress);
  joint.model.bodies[1].fixed = true;
  EXPECT_THROW(JointEnergy{joint}, InputError);
  EXPECT_THROW(parse_joint_model("kinematic", "--model"), InputError);
}


// The dynamic model's elastic-foundation contact (solver.contact: elastic_foundation) is the
// equilibrium model's law applied as a force: at rest, the force it puts on the spool is minus
// the contact energy's gradient in the spool's position.
TEST(ElasticContactField, its_force_at_rest_is_minus_the_contact_energys_gradient) {
  test::TempDir dir;
  Progress progress;
  JointSpec spec = equilibrium_hinge_spec(dir);
  const Joint eq = build_joint(spec, progress);
  spec.model = JointModel::dynamic;
  spec.dynamic.contact = DynamicContact::elastic_foundation;
  const Joint dyn = build_joint(spec, progress);
  ASSERT_EQ(dyn.model.force_fields.size(), 1u);
  EXPECT_TRUE(eq.model.force_fields.empty());
  ASSERT_EQ(dyn.model.no_collision, (std::vector<std::pair<int, int>>{{1, 0}}));

  JointEnergy energy(eq);
  Eigen::VectorXd q = energy.initial();
  q[0] = 0.4;
  q[1] = 0.01;
  q[4] -= 0.06;  // 0.06 mm into the groove, a little valgus: the layers carry tens of newtons
  const JointEnergy::Evaluation ev = energy.evaluate(q, EnergyInputs{}, true);
  State state;
  for (const Eigen::Isometry3d& X : energy.poses(q)) state.bodies.push_back({X, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  std::vector<BodyWrench> wrenches(2);
  std::vector<ContactPoint> contacts;
  dyn.model.force_fields[0]->clone()->add(dyn.model, state, wrenches, contacts);
  // E = E_contact - m g . x, and q[3..5] is the joint centre in the proximal anatomical frame [mm].
  const Eigen::Matrix3d R_WA = eq.model.bodies[0].X_WB.linear() * eq.X_PA.linear();
  const Eigen::Vector3d weight = eq.model.bodies[1].mass_kg * eq.model.gravity_W;
  const Eigen::Vector3d expected = -R_WA * ev.gradient.segment<3>(3) * 1e3 - weight;
  ASSERT_GT(expected.norm(), 10.0);
  EXPECT_LT((wrenches[1].force_N - expected).norm(), 1e-9 * expected.norm()) << wrenches[1].force_N.transpose() << " vs " << expected.transpose();
  EXPECT_EQ(wrenches[0].force_N, Eigen::Vector3d::Zero());  // the groove is fixed
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_NEAR(contacts[0].force_N, expected.norm(), 1e-9 * expected.norm());
  const State at_rest = energy.state(q, EnergyInputs{}, 0.0);
  ASSERT_EQ(at_rest.body_contacts.size(), 1u);
  EXPECT_NEAR(at_rest.body_contacts[0].penetration_m, contacts[0].penetration_m, 1e-15);
}

// Swept slowly, the dynamic model with the elastic foundation stays within 0.01 mm of the
// equilibrium model's poses of the same hinge (`arthro validate --scene hinge-agreement`).
TEST(ElasticContactField, the_dynamic_hinge_agrees_with_the_equilibrium_hinge) {
  Progress progress;
  const SceneResult r = run_scene("hinge-agreement", {}, progress);
  ASSERT_EQ(r.metrics.size(), 3u);
  for (const Metric& m : r.metrics) {
    EXPECT_TRUE(m.pass) << m.name;
    EXPECT_LT(m.value, m.name == "centre_apart_mm" ? 0.01 : 0.001) << m.name;
    std::printf("hinge-agreement: %s = %.3g (%s)\n", m.name.c_str(), m.value, m.note.c_str());
  }
  EXPECT_EQ(r.model, "equilibrium and dynamic");
}


}  // namespace
}  // namespace arthro::sim
