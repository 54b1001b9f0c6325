#include "mesh/decimate.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/subdivide.h"
#include "mesh/topology.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

#include <cstdio>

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

// The decimation target, on a bone: the sample radius' ground truth subdivided once
// (98 304 faces, denser than the 75 000 of the source work) to 7 000 faces, with the radial
// head (the articular end) as the region of interest. Inside it p99 distance to the
// undecimated mesh <= 0.05 mm, elsewhere <= 0.3 mm, still closed.
TEST(Decimate, bone_to_7000_faces_keeps_the_articular_region_within_0_05_mm) {
  const TriMesh truth = read_mesh(test::source_path("samples/elbow/truth/radius_truth.stl"), LengthUnit::mm);
  const TriMesh dense = subdivide_loop(truth, 1);
  ASSERT_EQ(dense.num_faces(), 98304);
  Eigen::Index top = 0;
  dense.V.col(1).maxCoeff(&top);
  DecimateConfig c;
  c.target_faces = 7000;
  c.roi.spheres.push_back({dense.V.row(top).transpose() - Eigen::Vector3d(0, 0.008, 0), 0.015});
  Progress progress;
  const DecimateResult r = decimate(dense, c, progress);
  EXPECT_EQ(r.mesh.num_faces(), 7000);
  EXPECT_TRUE(topology(r.mesh).closed_manifold());
  EXPECT_EQ(mesh_metrics(r.mesh).self_intersections, 0);
  // Distances both ways, split by region.
  const Eigen::MatrixX3d on_dense = sample_surface(dense, 100000, 1), on_coarse = sample_surface(r.mesh, 100000, 2);
  const auto d1 = point_to_mesh_distances(on_dense, r.mesh), d2 = point_to_mesh_distances(on_coarse, dense);
  const auto in1 = in_region(on_dense, c.roi), in2 = in_region(on_coarse, c.roi);
  std::vector<double> inside, outside;
  for (std::size_t i = 0; i < d1.size(); ++i) (in1[i] ? inside : outside).push_back(d1[i]);
  for (std::size_t i = 0; i < d2.size(); ++i) (in2[i] ? inside : outside).push_back(d2[i]);
  ASSERT_GT(inside.size(), 1000u);
  const DistanceStats roi = distance_stats(inside), rest = distance_stats(outside);
  RecordProperty("roi_p99_mm", std::to_string(roi.p99_m * 1e3));
  RecordProperty("rest_p99_mm", std::to_string(rest.p99_m * 1e3));
  std::printf("region p99 %.4f mm max %.4f mm (%d faces); elsewhere p99 %.4f mm max %.4f mm\n", roi.p99_m * 1e3, roi.max_m * 1e3, r.roi_faces_after,
              rest.p99_m * 1e3, rest.max_m * 1e3);
  EXPECT_LE(roi.p99_m, 0.05e-3);
  EXPECT_LE(rest.p99_m, 0.3e-3);
}

TEST(Decimate, region_near_another_mesh_and_box_regions_are_kept_dense) {
  // Two ellipsoids end to end, like two bones at a joint: the faces of the first within 3 mm of
  // the second are its "articular surface".
  const TriMesh a = test::ellipsoid(0.03, 0.01, 0.01, 5);
  TriMesh b = test::ellipsoid(0.03, 0.01, 0.01, 3);
  b.V.col(0).array() += 0.062;
  DecimateConfig near;
  near.target_faces = 1500;
  near.roi.near_mesh = b;
  near.roi.near_distance_m = 0.003;
  DecimateConfig box;
  box.target_faces = 1500;
  box.roi.boxes.push_back({Eigen::Vector3d(0.027, -0.01, -0.01), Eigen::Vector3d(0.031, 0.01, 0.01)});
  DecimateConfig plain;
  plain.target_faces = 1500;
  Progress progress;
  const TriMesh none = decimate(a, plain, progress).mesh;
  for (const DecimateConfig* c : {&near, &box}) {
    const DecimateResult r = decimate(a, *c, progress);
    EXPECT_GT(r.roi_faces_after, 2 * faces_in_region_count(none, c->roi));
    EXPECT_TRUE(topology(r.mesh).closed_manifold());
  }
}

TEST(Decimate, error_bound_stops_early) {
  const TriMesh shape = test::sphere(0.01, 5);
  Progress progress;
  DecimateConfig c;
  c.cost = DecimateCost::garland_heckbert;
  c.target_faces = 0;
  c.max_error_m = 0.01e-3;
  const DecimateResult r = decimate(shape, c, progress);
  EXPECT_LT(r.mesh.num_faces(), shape.num_faces());
  EXPECT_GT(r.mesh.num_faces(), 1000);
  EXPECT_LT(mesh_to_mesh_distance(r.mesh, shape, 20000).both.max_m, 0.05e-3);
  // Lindstrom-Turk's cost is not a distance: a bound on it is refused, naming the key.
  c.cost = DecimateCost::lindstrom_turk;
  try {
    decimate(shape, c, progress);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("garland_heckbert"), std::string::npos) << e.what();
  }
}

// At the same face budget Lindstrom-Turk's placement keeps a curved surface closer than
// Garland-Heckbert's plane quadrics (the bone scans' reason for the default: docs/benchmarks.md),
// and both keep it a closed 2-manifold.
TEST(Decimate, lindstrom_turk_is_closer_to_an_ellipsoid_than_garland_heckbert_at_the_same_faces) {
  const TriMesh shape = test::ellipsoid(0.03, 0.01, 0.015, 5);
  Progress progress;
  DecimateConfig c;
  c.target_faces = 1500;
  double mean[2];
  for (const DecimateCost cost : {DecimateCost::lindstrom_turk, DecimateCost::garland_heckbert}) {
    c.cost = cost;
    const TriMesh out = decimate(shape, c, progress).mesh;
    EXPECT_TRUE(topology(out).closed_manifold());
    EXPECT_LE(out.num_faces(), 1500);
    mean[cost == DecimateCost::lindstrom_turk ? 0 : 1] = mesh_to_mesh_distance(out, shape, 20000).both.mean_m;
  }
  EXPECT_LT(mean[0], 0.8 * mean[1]);  // 10.3 and 17.7 um on 2026-12-24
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
