#include "mesh/scan_to_surface.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "mesh/point_cloud_io.h"
#include "mesh/scan_sim.h"
#include "support/shapes.h"
#include "support/temp_dir.h"

namespace arthro::mesh {
namespace {

struct Case {
  const char* name;
  TriMesh shape;
  double mean_m, p99_m;
};

// Analytic shapes scanned by scan-sim (noise, outliers, holes) and reconstructed by the whole
// chain: the bounds are a few times the scan noise (0.05 mm).
TEST(ScanToSurface, analytic_shapes_come_back_closed_and_close) {
  const Case cases[] = {{"sphere", test::sphere(0.012, 5), 0.03e-3, 0.12e-3},
                        {"ellipsoid", test::ellipsoid(0.03, 0.012, 0.01, 5), 0.03e-3, 0.12e-3},
                        {"torus", test::torus(0.02, 0.007, 200, 80), 0.03e-3, 0.12e-3}};
  for (const Case& c : cases) {
    ScanSimConfig sim;
    sim.points = 15000;
    const PointCloud scan = simulate_scan(c.shape, sim);
    Progress progress;
    ScanToSurfaceConfig config;
    config.decimate.target_faces = 5000;
    const ScanToSurfaceResult r = scan_to_surface(scan, config, progress);
    EXPECT_TRUE(r.metrics.topology.closed_manifold()) << c.name;
    EXPECT_EQ(r.metrics.self_intersections, 0) << c.name;
    EXPECT_EQ(r.metrics.topology.components, 1) << c.name;
    const SymmetricDistance d = mesh_to_mesh_distance(r.mesh, c.shape, 50000);
    EXPECT_LT(d.both.mean_m, c.mean_m) << c.name;
    EXPECT_LT(d.both.p99_m, c.p99_m) << c.name;
    EXPECT_NEAR(r.metrics.volume_m3, signed_volume(c.shape), 0.01 * signed_volume(c.shape)) << c.name;
    EXPECT_TRUE(progress.warnings().empty()) << c.name;
  }
}

// The sample patient's humerus, the accuracy targets (mean <= 0.03 mm, p99 <= 0.15 mm
// to the ground truth). The symmetric Hausdorff distance (target 0.5 mm) is missed at one
// crease of the ground truth (see docs/benchmarks.md); the bound here guards against regressions.
TEST(ScanToSurface, sample_humerus_meets_the_accuracy_targets) {
  Progress progress;
  const PointCloud scan = read_point_cloud(test::source_path("samples/elbow/scans/humerus_scan.xyz"), LengthUnit::mm, progress);
  const TriMesh truth = read_mesh(test::source_path("samples/elbow/truth/humerus_truth.stl"), LengthUnit::mm);
  const ScanToSurfaceResult r = scan_to_surface(scan, {}, progress);
  EXPECT_EQ(r.mesh.num_faces(), 7000);
  EXPECT_TRUE(r.metrics.topology.closed_manifold());
  EXPECT_EQ(r.metrics.self_intersections, 0);
  const SymmetricDistance d = mesh_to_mesh_distance(r.mesh, truth, 200000);
  EXPECT_LE(d.both.mean_m, 0.03e-3);
  EXPECT_LE(d.both.p99_m, 0.15e-3);
  EXPECT_LE(d.both.max_m, 1.0e-3);
}

TEST(ScanToSurface, pcl_clouds_reconstruct_to_closed_manifolds) {
  // The bunny has 397 points: the default 7 000-face target is refused (see below), 700 works.
  for (auto [file, faces] : {std::pair{"tests/data/pointclouds/pcl_bun0.pcd", 700}, std::pair{"tests/data/pointclouds/pcl_milk.pcd", 7000}}) {
    Progress progress;
    const PointCloud scan = read_point_cloud(test::source_path(file), LengthUnit::m, progress);
    ScanToSurfaceConfig config;
    config.decimate.target_faces = faces;
    const ScanToSurfaceResult r = scan_to_surface(scan, config, progress);
    EXPECT_EQ(r.mesh.num_faces(), faces) << file;
    EXPECT_TRUE(r.metrics.topology.closed_manifold()) << file;
    EXPECT_EQ(r.metrics.self_intersections, 0) << file;
  }
}

TEST(ScanToSurface, too_few_points_for_the_face_target_is_a_process_error) {
  Progress progress;
  const PointCloud scan = read_point_cloud(test::source_path("tests/data/pointclouds/pcl_bun0.pcd"), LengthUnit::m, progress);
  try {
    scan_to_surface(scan, {}, progress);
    FAIL();
  } catch (const ProcessError& e) {
    EXPECT_NE(std::string(e.what()).find("too few for a 7000-face surface"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--target-faces"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace arthro::mesh
