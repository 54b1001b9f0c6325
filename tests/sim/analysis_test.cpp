// sim/analysis on motions whose answer is known: frames and Grood–Suntay angles on known
// rotations, the four COR estimators on a fixed axis, a rolling wheel (moving centre) and noisy
// data, and moment arms of a tendon over a pulley of known radius.
#include "sim/analysis.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/random.h"

namespace arthro::sim::analysis {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(JointAngles, round_trip_known_rotations_both_sides) {
  for (const Side side : {Side::right, Side::left})
    for (const double f : {0.0, 30.0, 90.0, 140.0})
      for (const double v : {-8.0, 0.0, 5.0})
        for (const double r : {-40.0, 0.0, 60.0}) {
          const JointAngles in{f * kDeg, v * kDeg, r * kDeg};
          const JointAngles out = joint_angles(rotation_from_angles(in, side), side);
          EXPECT_NEAR(out.flexion, in.flexion, 1e-12);
          EXPECT_NEAR(out.valgus, in.valgus, 1e-12);
          EXPECT_NEAR(out.internal, in.internal, 1e-12);
        }
}

TEST(JointAngles, flexion_moves_the_forearm_anterior_and_valgus_moves_it_lateral) {
  // Right arm, frames of ISB: Y up, Z lateral, X anterior; the forearm points down (-Y).
  const Eigen::Vector3d down(0, -1, 0);
  const Eigen::Vector3d flexed = rotation_from_angles({30 * kDeg, 0, 0}, Side::right) * down;
  EXPECT_GT(flexed.x(), 0.4);  // anterior
  const Eigen::Vector3d valgus = rotation_from_angles({0, 10 * kDeg, 0}, Side::right) * down;
  EXPECT_GT(valgus.z(), 0.1);  // right arm: lateral is +Z
  const Eigen::Vector3d valgus_left = rotation_from_angles({0, 10 * kDeg, 0}, Side::left) * down;
  EXPECT_LT(valgus_left.z(), -0.1);  // left arm: lateral is -Z
}

TEST(AnatomicalFrames, follow_isb_axes_from_landmarks) {
  const Eigen::Isometry3d H = humerus_frame({0, -0.29, -0.03}, {0, -0.29, 0.03}, {0, 0, 0}, Side::right);
  EXPECT_TRUE(H.translation().isApprox(Eigen::Vector3d(0, -0.29, 0)));
  EXPECT_TRUE(H.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  const Eigen::Isometry3d F = forearm_frame({0, -0.55, -0.02}, {0, -0.54, 0.03}, {0, -0.29, 0}, Side::right);
  EXPECT_NEAR(F.linear().determinant(), 1.0, 1e-12);
  EXPECT_GT(F.linear()(0, 0), 0.99);  // X anterior
  EXPECT_GT(F.linear()(1, 1), 0.99);  // Y up
  EXPECT_THROW(humerus_frame({0, 0, 0}, {0, 0, 0}, {0, 1, 0}, Side::right), std::exception);
}

// Rotation by theta about the axis through c along Z, applied to a body starting at X0.
Eigen::Isometry3d about(const Eigen::Vector3d& c, double theta, const Eigen::Isometry3d& X0) {
  return Eigen::Translation3d(c) * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-c) * X0;
}

struct Motion {
  std::vector<double> flexion;
  std::vector<Eigen::Isometry3d> X;
  std::vector<Eigen::Vector3d> p, v, w;  // tracked point, its velocity, angular velocity
};

// A hinge about the axis through c (Z direction) at 60 deg/s, frames every 2 ms.
Motion hinge(const Eigen::Vector3d& c, const Eigen::Vector3d& p_D) {
  Motion m;
  const double rate = 60 * kDeg;
  for (double t = 0; t <= 2.0; t += 0.002) {
    const double th = rate * t;
    m.flexion.push_back(th);
    m.X.push_back(about(c, th, Eigen::Isometry3d::Identity()));
    m.p.push_back(m.X.back() * p_D);
    m.w.push_back(Eigen::Vector3d(0, 0, rate));
    m.v.push_back(m.w.back().cross(m.p.back() - c));
  }
  return m;
}

TEST(CorEstimators, all_four_find_a_fixed_hinge_axis) {
  const Eigen::Vector3d c(0.01, -0.02, 0.005);
  const Eigen::Vector3d expect(0.01, -0.02, 0.0);  // the axis point nearest the origin
  const Motion m = hinge(c, {0.0, -0.25, 0.03});
  const CorOptions o;
  for (const CorPath& path : {cor_velocity(m.flexion, m.p, m.v, m.w, o), cor_window_fit(m.flexion, m.X, o), cor_helical_axis(m.flexion, m.X, o)}) {
    SCOPED_TRACE(path.method);
    ASSERT_GT(path.points.size(), 50u);
    EXPECT_EQ(path.skipped, 0);
    for (const auto& cp : path.points) EXPECT_LT((cp.p_A - expect).norm(), 1e-7);
    EXPECT_LT(path_range(path).range_3d_m, 1e-7);
  }
  const AxisMotion still = axis_motion(cor_helical_axis(m.flexion, m.X, o));
  EXPECT_GT(still.axes, 50);
  EXPECT_LT(still.translation_m, 1e-7);
  EXPECT_LT(still.rotation_rad, 1e-7);
  // Four points of one circle are coplanar: the centre of the circle, in the tracked point's plane.
  const CorPath four = cor_four_point(m.flexion, m.p, o);
  ASSERT_GT(four.points.size(), 50u);
  EXPECT_EQ(four.planar, static_cast<int>(four.points.size()));
  for (const auto& cp : four.points) {
    EXPECT_LT((cp.p_A - Eigen::Vector3d(0.01, -0.02, 0.03)).norm(), 1e-7);
    EXPECT_NEAR(cp.radius_m, (Eigen::Vector3d(0.0, -0.25, 0.03) - Eigen::Vector3d(0.01, -0.02, 0.03)).norm(), 1e-7);
  }
}

TEST(AxisMotion, an_axis_that_turns_and_slides_gives_its_largest_turn_and_slide) {
  // Axes in the y-z plane turning from 0 to 4 deg about x, through points 0 to 2 mm along x
  // (perpendicular to every axis, so each is its axis' point nearest the origin and where it
  // pierces the plane through the origin perpendicular to the mean axis).
  CorPath path{"helical_axis", {}, 0, 0};
  for (int k = 0; k <= 8; ++k) {
    const double a = 4.0 * kDeg * k / 8.0;
    CorPoint cp;
    cp.p_A = Eigen::Vector3d(0.002 * ((k * 5) % 9) / 8.0, 0, 0);  // not in order
    cp.axis_A = Eigen::Vector3d(0, std::sin(a), std::cos(a)) * (k == 3 ? -1.0 : 1.0);  // one axis in the other sense
    path.points.push_back(cp);
  }
  CorPoint none;  // a point of another method: no axis
  none.p_A = Eigen::Vector3d(1, 1, 1);
  path.points.push_back(none);
  const AxisMotion m = axis_motion(path);
  EXPECT_EQ(m.axes, 9);
  EXPECT_EQ(m.skipped, 0);
  EXPECT_NEAR(m.rotation_rad, 4.0 * kDeg, 1e-12);
  EXPECT_NEAR(m.translation_m, 0.002, 1e-12);
  EXPECT_EQ(axis_motion(CorPath{}).axes, 0);
}

TEST(CorEstimators, rolling_wheel_cor_is_the_moving_contact_point) {
  // A wheel of radius r rolls along y = 0; its instantaneous centre is the contact point (x, 0),
  // which moves r per radian.
  const double r = 0.02;
  Motion m;
  for (int i = 0; i <= 1000; ++i) {
    const double th = 0.001 * i;  // 1 rad/s, rolling towards -x for a positive rotation about +Z
    Eigen::Isometry3d X = Eigen::Translation3d(-r * th, r, 0) * Eigen::AngleAxisd(th, Eigen::Vector3d::UnitZ()) * Eigen::Isometry3d::Identity();
    m.flexion.push_back(th);
    m.X.push_back(X);
    m.p.push_back(X.translation());
    m.w.push_back(Eigen::Vector3d(0, 0, 1));
    m.v.push_back(Eigen::Vector3d(-r, 0, 0));
  }
  CorOptions o;
  o.window_rad = 5 * kDeg;
  const CorPath vel = cor_velocity(m.flexion, m.p, m.v, m.w, o);
  for (const auto& cp : vel.points) EXPECT_LT((cp.p_A - Eigen::Vector3d(-r * cp.flexion, 0, 0)).norm(), 1e-9);
  EXPECT_NEAR(path_range(vel).range_sagittal_m, r * 1.0, 1e-6);
  const CorPath fha = cor_helical_axis(m.flexion, m.X, o);
  ASSERT_FALSE(fha.points.empty());
  // Over a 5 deg window the finite axis sits at the mean contact point, below the line by
  // r (1 - cos(window/2)) / ... within a few micrometres.
  double worst = 0;
  for (const auto& cp : fha.points) worst = std::max(worst, (cp.p_A - Eigen::Vector3d(-r * cp.flexion, 0, 0)).norm());
  EXPECT_LT(worst, 2e-5) << fha.points.size();
}

TEST(CorEstimators, noisy_markers_give_bounded_error_and_still_motion_is_skipped) {
  const Eigen::Vector3d c(0.0, 0.0, 0.0);
  Motion m = hinge(c, {0.0, -0.05, 0.01});
  Rng rng(7);
  for (auto& p : m.p) p += 2e-5 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());  // 0.02 mm, the digitizer
  // The circle through four noisy points of a short arc is uncertain by about the noise over
  // the arc's sagitta times the radius: 20 deg windows err by millimetres, 60 deg by less than 1.
  CorOptions o;
  double worst_short = 0, worst_long = 0;
  for (const double window_deg : {20.0, 60.0}) {
    o.four_point_span_rad = window_deg * kDeg;
    const CorPath four = cor_four_point(m.flexion, m.p, o);
    ASSERT_FALSE(four.points.empty());
    double& worst = window_deg < 30 ? worst_short : worst_long;
    for (const auto& cp : four.points) worst = std::max(worst, cp.p_A.head<2>().norm());
  }
  EXPECT_LT(worst_long, 1e-3);
  EXPECT_LT(worst_long, worst_short);
  EXPECT_LT(worst_short, 0.05);  // bounded: never a huge number
  Motion still;
  for (int i = 0; i < 100; ++i) {
    still.flexion.push_back(0.0);
    still.X.push_back(Eigen::Isometry3d(Eigen::Translation3d(1e-4 * i, 0, 0)));
    still.p.push_back(still.X.back().translation());
    still.v.push_back(Eigen::Vector3d(0.1, 0, 0));
    still.w.push_back(Eigen::Vector3d::Zero());
  }
  const CorPath vel = cor_velocity(still.flexion, still.p, still.v, still.w, o);
  EXPECT_TRUE(vel.points.empty());
  EXPECT_EQ(vel.skipped, 100);
  EXPECT_TRUE(cor_helical_axis(still.flexion, still.X, o).points.empty());
  // Collinear tracked points (a translation with increasing "flexion") are skipped, not fitted.
  std::vector<double> fake_flexion;
  for (int i = 0; i < 100; ++i) fake_flexion.push_back(i * kDeg);
  const CorPath line = cor_four_point(fake_flexion, still.p, o);
  EXPECT_TRUE(line.points.empty());
  EXPECT_GT(line.skipped, 0);
}

TEST(MomentArms, tendon_over_a_pulley_has_the_pulley_radius) {
  const double r = 0.042;
  std::vector<double> theta, length;
  for (double th = 0; th <= 2.4; th += 0.01) {
    theta.push_back(th);
    length.push_back(0.30 - r * th);
  }
  const std::vector<double> at = {0.5, 1.0, 1.5};
  for (const double arm : moment_arm_excursion(theta, length, at, 5 * kDeg)) EXPECT_NEAR(arm, r, 1e-12);
  // The insertion on the pulley rim, pulled along the tangent.
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  for (const double th : {0.0, 0.7, 2.0}) {
    const Eigen::Vector3d p(r * std::cos(th), r * std::sin(th), 0.01);
    const Eigen::Vector3d u(std::sin(th), -std::cos(th), 0);
    EXPECT_NEAR(moment_arm_perpendicular(p, -u, Eigen::Vector3d::Zero(), axis), r, 1e-12);
  }
  const std::vector<double> none = moment_arm_excursion({0.0}, {0.3}, {0.0}, 0.1);
  EXPECT_TRUE(std::isnan(none[0]));
}

TEST(MomentArms, the_crossing_segment_is_where_the_path_passes_from_arm_to_forearm) {
  // Elbow at 90 deg about z: the arm along +y, the forearm along +x. A muscle from the arm down
  // past the joint in front of it to far along the forearm: origin on the arm, two nodes on the
  // arm's side of the bisecting plane (x < y), one past it, the insertion far down the forearm.
  const Eigen::Vector3d o = Eigen::Vector3d::Zero(), z = Eigen::Vector3d::UnitZ(), arm = Eigen::Vector3d::UnitY(), forearm = Eigen::Vector3d::UnitX();
  const std::vector<Eigen::Vector3d> path{{0.02, 0.20, 0}, {0.03, 0.10, 0}, {0.03, 0.04, 0}, {0.05, 0.03, 0}, {0.25, 0.01, 0}};
  EXPECT_EQ(crossing_segment(path, o, z, arm, forearm), 2);
  // The line of action there, not at the insertion: the moment arm is that segment's line's
  // distance from the axis (the line through (0.03, 0.04) and (0.05, 0.03)).
  const Eigen::Vector3d u = (path[2] - path[3]).normalized();
  const double expected = std::abs((path[3] - o).cross(u).z());
  EXPECT_NEAR(std::abs(moment_arm_perpendicular(path[3], u, o, z)), expected, 1e-15);
  EXPECT_GT(expected, 0.03);
  // In full extension the plane is perpendicular to the limb: the crossing is where y changes sign.
  const std::vector<Eigen::Vector3d> straight{{0.01, 0.10, 0}, {0.02, 0.01, 0}, {0.02, -0.01, 0}, {0.01, -0.20, 0}};
  EXPECT_EQ(crossing_segment(straight, o, z, arm, -arm), 1);
  // A path wholly on the arm's side (a muscle inserting at the joint), too short a path, or an
  // arm and forearm along one line: no crossing.
  EXPECT_EQ(crossing_segment({{0.01, 0.2, 0}, {0.02, 0.01, 0}}, o, z, arm, -arm), -1);
  EXPECT_EQ(crossing_segment({{0.01, 0.2, 0}}, o, z, arm, forearm), -1);
  EXPECT_EQ(crossing_segment(path, o, z, arm, arm), -1);
}

TEST(Curves, resample_interpolates_and_peak_finds_largest_magnitude) {
  const std::vector<double> x = {2.0, 0.0, 1.0};
  const std::vector<double> y = {4.0, 0.0, 1.0};
  const std::vector<double> got = resample(x, y, {0.5, 1.5, 3.0});
  EXPECT_DOUBLE_EQ(got[0], 0.5);
  EXPECT_DOUBLE_EQ(got[1], 2.5);
  EXPECT_TRUE(std::isnan(got[2]));
  const Peak p = peak({0, 1, 2, 3}, {0.1, -0.5, std::nan(""), 0.3});
  EXPECT_TRUE(p.found);
  EXPECT_DOUBLE_EQ(p.value, -0.5);
  EXPECT_DOUBLE_EQ(p.at, 1.0);
  const std::vector<std::size_t> branch = flexing_branch({0, 0.1, 0.5, 0.4, 0.2}, 1);
  EXPECT_EQ(branch, (std::vector<std::size_t>{1, 2}));
}

TEST(Curves, reversals_count_turns_back_beyond_the_threshold_not_the_noise) {
  std::vector<double> rising, hump, wave, noisy;
  for (int i = 0; i <= 100; ++i) {
    const double t = i / 100.0;
    rising.push_back(3 * t);
    hump.push_back(std::sin(M_PI * t));
    wave.push_back(std::sin(4 * M_PI * t));           // two periods: four turns
    noisy.push_back(3 * t + 0.2 * (i % 2 ? 1 : -1));  // rising, with +-0.2 of jitter
  }
  EXPECT_EQ(reversals(rising, 0.5), 0);
  EXPECT_EQ(reversals(hump, 0.5), 1);
  EXPECT_EQ(reversals(wave, 0.5), 4);
  EXPECT_EQ(reversals(noisy, 0.5), 0);
  EXPECT_GT(reversals(noisy, 0.1), 10);
  EXPECT_EQ(reversals(wave, 2.5), 0);  // turns smaller than the threshold are not counted
  EXPECT_EQ(reversals({}, 0.5), 0);
  EXPECT_EQ(reversals({1.0, std::nan(""), 0.0, 1.0}, 0.5), 1);
}

}  // namespace
}  // namespace arthro::sim::analysis
