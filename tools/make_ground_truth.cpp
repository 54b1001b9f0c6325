// Developer tool behind scripts/make-sample.sh: turns a low-poly, defective bone mesh (the
// OpenSim Arm26 geometry) into the dense, smooth, closed ground-truth surface of the sample.
// repair (orientation, non-manifold, self-intersections, holes) -> Loop subdivision ->
// volume-keeping smoothing. Prints what it fixed.
#include <cstdio>
#include <string>

#include "common/error.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/repair.h"
#include "mesh/smooth.h"
#include "mesh/subdivide.h"

int main(int argc, char** argv) {
  using namespace arthro;
  if (argc != 6) {
    std::fprintf(stderr, "usage: make_ground_truth IN UNITS(mm|m) OUT.stl LEVELS SMOOTH_ITERATIONS\n");
    return 2;
  }
  try {
    Progress progress;
    TriMesh mesh = mesh::read_mesh(argv[1], parse_length_unit(argv[2], "UNITS"));
    mesh::RepairConfig repair;
    auto repaired = mesh::repair_mesh(mesh, repair, progress);
    for (const auto& [k, v] : repaired.fixes) std::fprintf(stderr, "  %s: %lld\n", k.c_str(), static_cast<long long>(v));
    auto m = mesh::mesh_metrics(repaired.mesh);
    std::fprintf(stderr, "repaired: %lld faces, closed manifold %d, self-intersections %lld, holes open %lld\n", (long long)m.faces,
                 m.topology.closed_manifold(), (long long)m.self_intersections, (long long)repaired.holes_left_open);
    TriMesh dense = mesh::subdivide_loop(repaired.mesh, std::stoi(argv[4]));
    mesh::SmoothConfig smooth;
    smooth.iterations = std::stoi(argv[5]);
    dense = mesh::smooth(dense, smooth, progress);
    m = mesh::mesh_metrics(dense);
    std::fprintf(stderr, "truth: %lld faces, closed manifold %d, self-intersections %lld, volume %.1f mm^3\n", (long long)m.faces,
                 m.topology.closed_manifold(), (long long)m.self_intersections, m.volume_m3 * 1e9);
    if (!m.topology.closed_manifold() || m.self_intersections > 0) return 1;
    mesh::MeshWriteOptions options;
    options.header = "arthro ground truth";
    mesh::write_mesh(argv[3], dense, options);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_ground_truth: %s\n", e.what());
    return 2;
  }
}
