#include "mesh/reconstruct.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "mesh/cleanup.h"
#include "mesh/metrics.h"
#include "mesh/scan_sim.h"
#include "mesh/topology.h"
#include "support/shapes.h"

namespace arthro::mesh {
namespace {

PointCloud sphere_scan(bool normals, int points = 6000) {
  ScanSimConfig sim;
  sim.points = points;
  sim.outlier_fraction = 0;
  sim.holes = 0;
  sim.noise_m = 0.02e-3;
  sim.normals = normals;
  return simulate_scan(test::sphere(0.01, 5), sim);
}

TEST(Reconstruct, poisson_gives_a_closed_sphere_close_to_the_truth) {
  const PointCloud scan = sphere_scan(true);
  Progress progress;
  const TriMesh m = reconstruct_surface(scan, average_spacing(scan.P), {}, progress);
  EXPECT_TRUE(topology(m).closed_manifold());
  const auto d = distance_stats(point_to_mesh_distances(m.V, test::sphere(0.01, 5)));
  EXPECT_LT(d.mean_m, 0.05e-3);
}

TEST(Reconstruct, fit_to_points_removes_poisson_bias) {
  const PointCloud scan = sphere_scan(true);
  Progress progress;
  const double spacing = average_spacing(scan.P);
  TriMesh m = reconstruct_surface(scan, spacing, {}, progress);
  const TriMesh truth = test::sphere(0.01, 6);
  const double before = distance_stats(point_to_mesh_distances(m.V, truth)).mean_m;
  const int moved = fit_to_points(m, scan, 48, 2 * spacing, 0.5 * spacing);
  const double after = distance_stats(point_to_mesh_distances(m.V, truth)).mean_m;
  EXPECT_GT(moved, m.num_vertices() * 9 / 10);
  EXPECT_LT(after, before);
  EXPECT_LT(after, 0.01e-3);
}

TEST(Reconstruct, advancing_front_needs_no_normals) {
  const PointCloud scan = sphere_scan(false, 3000);
  Progress progress;
  ReconstructConfig c;
  c.method = ReconstructionMethod::advancing_front;
  const TriMesh m = reconstruct_surface(scan, average_spacing(scan.P), c, progress);
  EXPECT_GT(m.num_faces(), 5000);
  EXPECT_LT(topology(m).boundary_edges, m.num_faces() / 20);
}

TEST(Reconstruct, poisson_without_normals_is_an_input_error) {
  Progress progress;
  const PointCloud scan = sphere_scan(false, 500);
  EXPECT_THROW(reconstruct_surface(scan, average_spacing(scan.P), {}, progress), InputError);
}

}  // namespace
}  // namespace arthro::mesh
