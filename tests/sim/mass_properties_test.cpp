// Mass properties are exact for polyhedra: checked on solids with closed-form values.
#include "sim/mass_properties.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "common/units.h"
#include "support/shapes.h"

namespace arthro::sim {
namespace {

// Regular n-gon prism around z, circumradius r, height h, centred on the origin.
TriMesh prism(int n, double r, double h) {
  TriMesh m;
  m.V.resize(2 * n + 2, 3);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * i / n;
    m.V.row(i) << r * std::cos(a), r * std::sin(a), -h / 2;
    m.V.row(n + i) << r * std::cos(a), r * std::sin(a), h / 2;
  }
  m.V.row(2 * n) << 0, 0, -h / 2;
  m.V.row(2 * n + 1) << 0, 0, h / 2;
  m.F.resize(4 * n, 3);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.F.row(4 * i) << i, j, n + j;
    m.F.row(4 * i + 1) << i, n + j, n + i;
    m.F.row(4 * i + 2) << 2 * n, j, i;
    m.F.row(4 * i + 3) << 2 * n + 1, n + i, n + j;
  }
  return m;
}

TEST(MassProperties, box_matches_closed_form_anywhere_in_space) {
  const double rho = 1850;  // cortical bone [kg/m^3]
  const Eigen::Vector3d e(0.04, 0.02, 0.3);
  TriMesh box = test::box(-e / 2, e / 2);
  // Rotate and move it: the result must follow exactly.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, -0.25, 0.4);
  for (Eigen::Index v = 0; v < box.num_vertices(); ++v) box.V.row(v) = (R * box.V.row(v).transpose() + t).transpose();
  const MassProperties mp = mass_properties(box, rho);
  const double m = rho * e.prod();
  EXPECT_NEAR(mp.mass_kg / m - 1, 0, 1e-12);
  EXPECT_NEAR((mp.p_com - t).norm(), 0, 1e-12);
  const Eigen::Matrix3d I_local = m / 12 * Eigen::Vector3d(e.y() * e.y() + e.z() * e.z(), e.x() * e.x() + e.z() * e.z(), e.x() * e.x() + e.y() * e.y()).asDiagonal();
  const Eigen::Matrix3d I = R * I_local * R.transpose();
  EXPECT_LT((mp.I_com - I).norm() / I.norm(), 1e-10);
}

TEST(MassProperties, prism_matches_closed_form_of_the_polygon_cylinder) {
  const double rho = 1000, r = 0.02, h = 0.1;
  for (int n : {3, 8, 64}) {
    const MassProperties mp = mass_properties(prism(n, r, h), rho);
    const double area = 0.5 * n * r * r * std::sin(2 * kPi / n);
    const double polar = n * std::pow(r, 4) / 12 * std::sin(2 * kPi / n) * (2 + std::cos(2 * kPi / n));
    const double m = rho * area * h;
    EXPECT_NEAR(mp.mass_kg / m - 1, 0, 1e-12) << n;
    EXPECT_NEAR(mp.p_com.norm(), 0, 1e-15) << n;
    EXPECT_NEAR(mp.I_com(2, 2) / (rho * h * polar) - 1, 0, 1e-10) << n;
    const double ixx = rho * (h * polar / 2 + area * h * h * h / 12);
    EXPECT_NEAR(mp.I_com(0, 0) / ixx - 1, 0, 1e-10) << n;
    EXPECT_NEAR(mp.I_com(1, 1) / ixx - 1, 0, 1e-10) << n;
    EXPECT_NEAR(mp.I_com(0, 1), 0, 1e-12 * ixx) << n;
  }
}

TEST(MassProperties, cylinder_and_sphere_converge_to_the_analytic_solid_within_1e_minus_6) {
  const double rho = 1000;
  // Cylinder: the n-gon prism's error falls as 1/n^2; at n = 4096 it is below 1e-6.
  {
    const double r = 0.02, h = 0.1;
    const MassProperties mp = mass_properties(prism(4096, r, h), rho);
    const double m = rho * kPi * r * r * h;
    EXPECT_NEAR(mp.mass_kg / m - 1, 0, 1e-6);
    EXPECT_NEAR(mp.I_com(2, 2) / (0.5 * m * r * r) - 1, 0, 1e-6);
    EXPECT_NEAR(mp.I_com(0, 0) / (m * (3 * r * r + h * h) / 12) - 1, 0, 1e-6);
  }
  // Sphere: icospheres at two levels, Richardson-extrapolated (error ~ edge^2 ~ 4^-level).
  {
    const double r = 0.025;
    const MassProperties a = mass_properties(test::sphere(r, 5), rho), b = mass_properties(test::sphere(r, 6), rho);
    const double m = rho * 4.0 / 3.0 * kPi * r * r * r;
    const double mass = (4 * b.mass_kg - a.mass_kg) / 3, inertia = (4 * b.I_com(0, 0) - a.I_com(0, 0)) / 3;
    EXPECT_NEAR(mass / m - 1, 0, 1e-6);
    EXPECT_NEAR(inertia / (0.4 * m * r * r) - 1, 0, 1e-6);
    EXPECT_NEAR(b.I_com(0, 1), 0, 1e-9 * b.I_com(0, 0));
  }
}

TEST(MassProperties, open_inward_or_empty_meshes_and_bad_density_are_input_errors) {
  TriMesh open = test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  open.F.conservativeResize(open.F.rows() - 1, 3);
  EXPECT_THROW(mass_properties(open, 1000), InputError);
  TriMesh inward = test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  inward.F.col(1).swap(inward.F.col(2));
  try {
    mass_properties(inward, 1000, "body 'ulna'");
    FAIL() << "inward mesh accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("body 'ulna'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(mass_properties(TriMesh{}, 1000), InputError);
  const TriMesh box = test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  EXPECT_THROW(mass_properties(box, -1), InputError);
  EXPECT_THROW(mass_properties(box, 0), InputError);
  EXPECT_THROW(mass_properties(box, std::nan("")), InputError);
}

}  // namespace
}  // namespace arthro::sim
