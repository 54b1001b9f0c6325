#include "export/overhang.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "support/shapes.h"

namespace arthro::exporter {
namespace {

// Octahedron of radius r: every lower face is 54.74 deg from the horizontal.
TriMesh octahedron(double r) {
  TriMesh m;
  m.V = (Eigen::MatrixX3d(6, 3) << r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r, 0, 0, 0, r, 0, 0, -r).finished();
  m.F = (Eigen::MatrixX3i(8, 3) << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5).finished();
  return m;
}

TEST(Overhang, faces_steeper_than_the_limit_need_no_support) {
  const OverhangCheck c = check_overhangs(octahedron(0.01), Eigen::Vector3d::UnitZ(), 45 * M_PI / 180);
  EXPECT_EQ(c.region_count, 0);
  EXPECT_EQ(c.area_m2, 0.0);
}

TEST(Overhang, faces_flatter_than_the_limit_form_one_region_with_its_angle_and_area) {
  const double r = 0.01;
  const OverhangCheck c = check_overhangs(octahedron(r), Eigen::Vector3d::UnitZ(), 60 * M_PI / 180);
  ASSERT_EQ(c.region_count, 1);
  EXPECT_EQ(c.regions[0].faces, 4);
  EXPECT_NEAR(c.regions[0].flattest_rad, std::atan(std::sqrt(2.0)), 1e-9);  // 54.74 deg
  EXPECT_NEAR(c.area_m2, 4 * std::sqrt(3.0) / 4 * 2 * r * r, 1e-12);
  EXPECT_LT(c.regions[0].p_m.z(), 0);
}

TEST(Overhang, the_face_on_the_build_plate_is_supported) {
  const OverhangCheck c = check_overhangs(test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.005)), Eigen::Vector3d::UnitZ(), 45 * M_PI / 180);
  EXPECT_EQ(c.region_count, 0);
  // Built upside down along x, the bottom is again on the plate.
  EXPECT_EQ(check_overhangs(test::box(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.02, 0.01, 0.005)), -Eigen::Vector3d::UnitX(), 45 * M_PI / 180).region_count, 0);
}

TEST(Overhang, bad_direction_or_angle_is_refused) {
  EXPECT_THROW(check_overhangs(octahedron(1), Eigen::Vector3d::Zero(), 0.5), InputError);
  EXPECT_THROW(check_overhangs(octahedron(1), Eigen::Vector3d::UnitZ(), 0.0), InputError);
  EXPECT_THROW(check_overhangs(octahedron(1), Eigen::Vector3d::UnitZ(), M_PI / 2), InputError);
}

}  // namespace
}  // namespace arthro::exporter
