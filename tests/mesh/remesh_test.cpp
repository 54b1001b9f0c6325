#include "mesh/remesh.h"

#include <gtest/gtest.h>

#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(Remesh, edges_approach_the_target_length_and_stay_closed) {
  Progress progress;
  RemeshConfig c;
  c.edge_length_m = 1e-3;
  const TriMesh out = remesh(test::sphere(0.01, 2), c, progress);
  EXPECT_TRUE(topology(out).closed_manifold());
  double sum = 0;
  int n = 0;
  for (Eigen::Index f = 0; f < out.num_faces(); ++f)
    for (int k = 0; k < 3; ++k, ++n) sum += (out.V.row(out.F(f, k)) - out.V.row(out.F(f, (k + 1) % 3))).norm();
  EXPECT_NEAR(sum / n, 1e-3, 0.25e-3);
}

TEST(Remesh, zero_length_means_off) {
  Progress progress;
  const TriMesh s = test::sphere(0.01, 1);
  EXPECT_EQ(remesh(s, {}, progress).F, s.F);
}

}  // namespace
}  // namespace arthro::mesh
