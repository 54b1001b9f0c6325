#include "mesh/decimate.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/metrics.h"
#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

int faces_in_region_count(const TriMesh& m, const RegionOfInterest& roi) {
  const auto inside = in_region(m.V, roi);
  int n = 0;
  for (Eigen::Index f = 0; f < m.num_faces(); ++f)
    n += inside[static_cast<std::size_t>(m.F(f, 0))] || inside[static_cast<std::size_t>(m.F(f, 1))] || inside[static_cast<std::size_t>(m.F(f, 2))];
  return n;
}

TEST(Decimate, keeps_closed_manifold_and_volume_within_one_percent) {
  for (const TriMesh& shape : {test::sphere(0.01, 5), test::ellipsoid(0.03, 0.01, 0.008, 5), test::torus(0.02, 0.006, 160, 64)}) {
    Progress progress;
    DecimateConfig c;
    c.target_faces = 2000;
    const DecimateResult r = decimate(shape, c, progress);
    const MeshMetrics m = mesh_metrics(r.mesh);
    EXPECT_LE(m.faces, 2000);
    EXPECT_GE(m.faces, 1990);
    EXPECT_TRUE(m.topology.closed_manifold());
    EXPECT_EQ(m.self_intersections, 0);
    EXPECT_NEAR(m.volume_m3, signed_volume(shape), 0.01 * signed_volume(shape));
    // Euler characteristic V - E + F = 2 - 2g is kept (sphere 2, torus 0).
    EXPECT_EQ(m.vertices - m.faces / 2, shape.num_vertices() - shape.num_faces() / 2);
  }
}

TEST(Decimate, region_of_interest_stays_denser_and_closer) {
  const TriMesh shape = test::ellipsoid(0.03, 0.01, 0.01, 5);
  DecimateConfig plain;
  plain.target_faces = 1500;
  DecimateConfig weighted = plain;
  weighted.roi.spheres.push_back({Eigen::Vector3d(0.03, 0, 0), 0.01});
  Progress progress;
  const DecimateResult a = decimate(shape, plain, progress), b = decimate(shape, weighted, progress);
  const auto inside = in_region(sample_surface(shape, 20000, 1), weighted.roi);
  auto roi_error = [&](const TriMesh& m) {
    const Eigen::MatrixX3d samples = sample_surface(shape, 20000, 1);
    const auto d = point_to_mesh_distances(samples, m);
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < d.size(); ++i)
      if (inside[i]) { sum += d[i]; ++n; }
    return sum / n;
  };
  EXPECT_GT(b.roi_faces_after, 2 * faces_in_region_count(a.mesh, weighted.roi));
  EXPECT_LT(roi_error(b.mesh), 0.5 * roi_error(a.mesh));
  EXPECT_TRUE(topology(b.mesh).closed_manifold());
}

TEST(Decimate, error_bound_stops_early) {
  const TriMesh shape = test::sphere(0.01, 5);
  Progress progress;
  DecimateConfig c;
  c.target_faces = 0;
  c.max_error_m = 0.01e-3;
  const DecimateResult r = decimate(shape, c, progress);
  EXPECT_LT(r.mesh.num_faces(), shape.num_faces());
  EXPECT_GT(r.mesh.num_faces(), 1000);
  EXPECT_LT(mesh_to_mesh_distance(r.mesh, shape, 20000).both.max_m, 0.05e-3);
}

TEST(Decimate, open_mesh_is_refused_and_zero_targets_mean_off) {
  TriMesh open = test::sphere(0.01, 2);
  open.F.conservativeResize(open.F.rows() - 1, 3);
  Progress progress;
  EXPECT_THROW(decimate(open, {}, progress), InputError);
  DecimateConfig off;
  off.target_faces = 0;
  const TriMesh s = test::sphere(0.01, 3);
  EXPECT_EQ(decimate(s, off, progress).mesh.F, s.F);
}

}  // namespace
}  // namespace arthro::mesh
