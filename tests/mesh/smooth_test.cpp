#include "mesh/smooth.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/random.h"
#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

double radial_spread(const TriMesh& m) {
  const Eigen::VectorXd r = m.V.rowwise().norm();
  return std::sqrt((r.array() - r.mean()).square().mean());
}

TEST(Smooth, removes_noise_and_keeps_the_volume) {
  TriMesh m = test::sphere(0.01, 4);
  Rng rng(3);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V.row(v) *= 1.0 + 0.01 * rng.normal();
  const double volume = signed_volume(m);
  Progress progress;
  SmoothConfig c;
  c.iterations = 10;
  const TriMesh s = smooth(m, c, progress);
  EXPECT_NEAR(signed_volume(s), volume, 1e-9 * volume);
  EXPECT_LT(radial_spread(s), 0.5 * radial_spread(m));
  EXPECT_EQ(s.F, m.F);
}

TEST(Smooth, zero_iterations_is_the_identity_and_bad_weights_are_errors) {
  const TriMesh m = test::sphere(0.01, 2);
  Progress progress;
  EXPECT_EQ(smooth(m, {}, progress).V, m.V);
  SmoothConfig c;
  c.iterations = 1;
  c.mu = 0.3;
  EXPECT_THROW(smooth(m, c, progress), InputError);
}

}  // namespace
}  // namespace arthro::mesh
