#include "mesh/subdivide.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

TEST(Subdivide, each_level_quadruples_faces_and_keeps_closed) {
  const TriMesh s = test::sphere(1.0, 1);
  const TriMesh d = subdivide_loop(s, 2);
  EXPECT_EQ(d.num_faces(), 16 * s.num_faces());
  EXPECT_TRUE(topology(d).closed_manifold());
}

TEST(Subdivide, open_mesh_is_refused) {
  TriMesh m = test::sphere(1.0, 1);
  m.F.conservativeResize(m.F.rows() - 1, 3);
  EXPECT_THROW(subdivide_loop(m, 1), InputError);
}

}  // namespace
}  // namespace arthro::mesh
