#include "imaging/triangle.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace arthro::imaging {
namespace {

TEST(Triangle, angles_by_the_law_of_cosines_sum_to_180) {
  const TriangleMeasure t = measure_triangle({Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0), Eigen::Vector2d(0, 3)}, "t");
  EXPECT_NEAR(t.angles_deg[0], 90, 1e-9);
  EXPECT_NEAR(t.angles_deg[1], 36.86989764584402, 1e-9);
  EXPECT_NEAR(t.angles_deg[0] + t.angles_deg[1] + t.angles_deg[2], 180, 1e-9);
  EXPECT_NEAR(t.sides_px[0], 5, 1e-12);
  EXPECT_NEAR(t.area_px2, 6, 1e-12);
}

TEST(Triangle, collinear_markers_are_an_input_error) {
  EXPECT_THROW(measure_triangle({Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 0), Eigen::Vector2d(200, 0.5)}, "before"), InputError);
  EXPECT_THROW(measure_triangle({Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)}, "before"), InputError);
}

TEST(Triangle, anatomical_order_puts_the_far_marker_third_and_lateral_first) {
  // Epicondyles near the top, 60 px apart; styloid 400 px below.
  const std::vector<Eigen::Vector2d> pts{Eigen::Vector2d(530, 420), Eigen::Vector2d(500, 800), Eigen::Vector2d(470, 400)};
  const Markers left = order_markers(pts, LateralSide::left);
  EXPECT_EQ(left[2], pts[1]);
  EXPECT_EQ(left[0], pts[2]);  // x = 470 is on the viewer's left
  const Markers right = order_markers(pts, LateralSide::right);
  EXPECT_EQ(right[0], pts[0]);
  // Upside down (styloid above): left and right follow the forearm, not the image.
  const std::vector<Eigen::Vector2d> flipped{Eigen::Vector2d(530, 400), Eigen::Vector2d(500, 20), Eigen::Vector2d(470, 420)};
  EXPECT_EQ(order_markers(flipped, LateralSide::left)[0], flipped[0]);
}

TEST(Triangle, laxity_uses_the_source_definitions) {
  const Markers before{Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 0), Eigen::Vector2d(50, 400)};
  Markers after = before;
  after[2] = Eigen::Vector2d(70, 400);
  const Laxity l = laxity(before, after);
  EXPECT_NEAR(l.alpha_distortion_deg, l.after_measure.angles_deg[1] - l.before_measure.angles_deg[1], 1e-12);
  EXPECT_NEAR(l.distortion_deg[0] + l.distortion_deg[1] + l.distortion_deg[2], 0, 1e-9);
  EXPECT_NEAR(l.area_change_percent, 0, 1e-9);  // same base and height
  after[2] = Eigen::Vector2d(50, 200);
  EXPECT_NEAR(laxity(before, after).area_change_percent, 100, 1e-9);  // area(before)/area(after) * 100 - 100
}

TEST(Triangle, manual_markers_parse_or_name_the_problem) {
  const Markers m = parse_markers("10,20;30.5,40;50,60", "--markers");
  EXPECT_EQ(m[1], Eigen::Vector2d(30.5, 40));
  for (const char* bad : {"10,20;30,40", "10,20;30,40;50", "a,b;1,2;3,4", "1,2;3,4;5,6;7,8", "1,2;3,nan;5,6"})
    EXPECT_THROW(parse_markers(bad, "--markers"), InputError) << bad;
}

}  // namespace
}  // namespace arthro::imaging
