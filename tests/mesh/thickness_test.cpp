#include "mesh/thickness.h"

#include <gtest/gtest.h>

#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(WallThickness, a_box_is_as_thick_as_its_sides) {
  const TriMesh box = test::box({0, 0, 0}, {0.010, 0.020, 0.030});
  const WallThickness t = wall_thickness(box);
  EXPECT_NEAR(t.min_m, 0.010, 1e-12);
  EXPECT_EQ(t.rays_escaped, 0);
  for (Eigen::Index f = 0; f < box.num_faces(); ++f) {
    const Eigen::Vector3d n = (box.V.row(box.F(f, 1)) - box.V.row(box.F(f, 0))).cross(box.V.row(box.F(f, 2)) - box.V.row(box.F(f, 0))).normalized();
    const double expected = std::abs(n.x()) > 0.5 ? 0.010 : std::abs(n.y()) > 0.5 ? 0.020 : 0.030;
    EXPECT_NEAR(t.per_face_m[static_cast<std::size_t>(f)], expected, 1e-12) << f;
  }
}

TEST(WallThickness, a_sphere_is_its_diameter_thick) {
  const WallThickness t = wall_thickness(test::sphere(0.01, 4));
  EXPECT_NEAR(t.min_m, 0.02, 0.0005);
}

TEST(WallThickness, an_inside_out_mesh_lets_every_ray_escape) {
  TriMesh box = test::box({0, 0, 0}, {0.01, 0.01, 0.01});
  box.F.col(1).swap(box.F.col(2));
  EXPECT_EQ(wall_thickness(box).rays_escaped, box.num_faces());
}

TEST(ThinRegions, a_thin_plate_gives_its_two_faces_with_their_location) {
  const TriMesh plate = test::box({0, 0, 0}, {0.020, 0.020, 0.0005});
  const WallThickness t = wall_thickness(plate);
  const auto regions = thin_regions(plate, t, 0.0008);
  ASSERT_EQ(regions.size(), 2u);  // top and bottom share no vertex
  for (const auto& r : regions) {
    EXPECT_NEAR(r.min_thickness_m, 0.0005, 1e-12);
    EXPECT_EQ(r.faces, 2);
    EXPECT_NEAR(r.area_m2, 0.020 * 0.020, 1e-12);
  }
  EXPECT_TRUE(thin_regions(plate, t, 0.0004).empty());
}

}  // namespace
}  // namespace arthro::mesh
