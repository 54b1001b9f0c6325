// Engine speed: steps per second of each validation scene, of a 20-segment chain wrapping the
// sample humerus (a static triangle mesh), and of a moving concave body collided as a sphere
// shell and as a convex decomposition, and of the sample elbow's passive sweep. Also reports how closely each concave representation
// follows the true surface of the sample ulna. Run: build/bench/sim_bench
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>

#include "mesh/decimate.h"
#include "mesh/mesh_io.h"
#include "mesh/metrics.h"
#include "mesh/normals.h"
#include "pipeline/joint_config.h"
#include "sim/convex_decomposition.h"
#include "sim/joint.h"
#include "sim/protocol.h"
#include "sim/validation.h"
#include "sim/world.h"
#include "support/shapes.h"

namespace arthro::sim {
namespace {

TriMesh sample(const char* bone) {
  return mesh::read_mesh(std::string(ARTHRO_SOURCE_DIR) + "/samples/elbow/truth/" + bone + "_truth.stl", LengthUnit::mm);
}

// The sample humerus as the fixed, concave (BVH) partner.
Body fixed_mesh(const std::string& name, const TriMesh& mesh) {
  Body b;
  b.name = name;
  b.fixed = true;
  b.shape.kind = ShapeKind::mesh;
  b.shape.mesh = mesh;
  return b;
}

// HACD's time grows steeply with faces (the 26 000-face ulna takes minutes): decimate first.
TriMesh coarse(const TriMesh& m, int faces) {
  mesh::DecimateConfig config;
  config.cost = mesh::DecimateCost::garland_heckbert;
  config.target_faces = faces;
  Progress progress;
  return mesh::decimate(m, config, progress).mesh;
}

void BM_scene(benchmark::State& state, const std::string& scene) {
  long steps = 0;
  double simulated = 0;
  for (auto _ : state) {
    Progress progress;
    const SceneResult r = run_scene(scene, {}, progress);
    steps += r.steps;
    simulated += r.sim_seconds;
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

// A 20-node chain (thesis segment values: 0.1 kg, 500 N/m) between two world points, draped
// over the humerus shaft 150 mm below the head; 1 ms step.
Model chain_over_humerus() {
  const TriMesh humerus = sample("humerus");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  int n = 0;
  const double y0 = humerus.V.col(1).maxCoeff() - 0.15;
  double top = -1;
  for (Eigen::Index v = 0; v < humerus.num_vertices(); ++v)
    if (std::abs(humerus.V(v, 1) - y0) < 0.003) c += humerus.V.row(v).transpose(), ++n;
  c /= n;
  for (Eigen::Index v = 0; v < humerus.num_vertices(); ++v)
    if (std::abs(humerus.V(v, 1) - y0) < 0.003) top = std::max(top, humerus.V(v, 2) - c.z());
  Model model;
  model.gravity_W.setZero();
  model.bodies.push_back(fixed_mesh("humerus", humerus));
  Tissue t;
  t.name = "band";
  t.origin = {-1, c + Eigen::Vector3d(-0.03, -0.01, 0.0)};
  t.insertion = {-1, c + Eigen::Vector3d(0.03, 0.01, 0.0)};
  t.via = {{-1, c + Eigen::Vector3d(0, 0, top + 0.01)}};
  t.nodes = 20;
  t.node_mass_kg = 0.1;
  t.stiffness_N_per_m = 500.0 / 21;
  t.damping_Ns_per_m = 5.0 / 21;
  t.node_damping = 0.99;
  t.slack_length_m = 0.03;
  t.overstretch_limit = 0;
  model.tissues.push_back(t);
  return model;
}

// Steps the world once per iteration; reports steps/s, the real-time factor and the contacts.
void step_loop(benchmark::State& state, World& world) {
  long steps = 0;
  for (auto _ : state) {
    world.step();
    ++steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["x_real_time"] = benchmark::Counter(steps * world.model().solver.time_step_s, benchmark::Counter::kIsRate);
  state.counters["contacts"] = world.state().contacts;
}

void BM_chain_over_humerus_mesh(benchmark::State& state) {
  const Model model = chain_over_humerus();
  World world(model);
  step_loop(state, world);
  state.counters["length_mm"] = world.state().tissues[0].length_m * 1e3;
}

// The ulna, free, falling onto the humerus shaft as a sphere shell or HACD hulls.
Model ulna_on_humerus(bool hulls) {
  const TriMesh ulna = sample("ulna"), humerus = sample("humerus");
  Model model;
  model.bodies.push_back(fixed_mesh("humerus", humerus));
  Body floor;
  floor.name = "floor";
  floor.fixed = true;
  floor.shape.kind = ShapeKind::plane;
  floor.shape.offset_m = -0.1;
  model.bodies.push_back(floor);
  Shape shape;
  if (hulls) {
    shape.kind = ShapeKind::convex_decomposition;
    shape.mesh = coarse(ulna, 2000);
    shape.clusters = 8;
    shape.concavity_m = 0.002;
  } else {
    shape = sphere_shell(ulna, 0.0015, 0.002);
  }
  Body b = body_from_mesh("ulna", ulna, 1850, shape);
  // Lie it across the humerus shaft, 20 mm above it.
  b.X_WB.linear() = Eigen::AngleAxisd(0.5 * 3.14159265358979, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.X_WB.translation() = Eigen::Vector3d(0.15, -0.15, 0.05);
  model.bodies.push_back(b);
  return model;
}

void BM_concave_body(benchmark::State& state) {
  const bool hulls = state.range(0) == 1;
  const auto t0 = std::chrono::steady_clock::now();
  const Model model = ulna_on_humerus(hulls);
  World world(model);
  state.counters["build_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  step_loop(state, world);
  state.SetLabel(hulls ? "convex_decomposition" : "sphere_shell");
}

// The sample elbow's full passive sweep (settle, 0 -> 150 deg target -> -10 deg at 90 deg/s,
// 1 ms step, the validation scenes' accuracy): wall time and real-time factor on one core.
void BM_elbow_passive_sweep(benchmark::State& state) {
  const JointSpec spec = pipeline::load_joint_spec(std::string(ARTHRO_SOURCE_DIR) + "/samples/elbow/joint.yaml");
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  double simulated = 0;
  for (auto _ : state) {
    const std::vector<Run> runs = run_protocol(joint, Protocol::flexion_passive, progress);
    simulated += runs.front().recording.frames.back().time_s;
  }
  state.counters["x_real_time"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["simulated_s"] = simulated / static_cast<double>(state.iterations());
  state.counters["shell_spheres"] = joint.shell_spheres[1] + joint.shell_spheres[2];
}

// Fidelity, not speed: how far each representation's collision surface lies from the ulna.
void report_fidelity() {
  const TriMesh ulna = sample("ulna");
  const auto hulls = convex_decomposition(coarse(ulna, 2000), 8, 0.002);
  Eigen::MatrixX3d hull_points(0, 3);
  for (const auto& h : hulls) {
    hull_points.conservativeResize(hull_points.rows() + h.num_vertices(), 3);
    hull_points.bottomRows(h.num_vertices()) = h.V;
  }
  // Hull vertices lie on the mesh; their faces bridge concavities: sample the hull faces.
  Eigen::MatrixX3d samples(0, 3);
  for (const auto& h : hulls)
    for (Eigen::Index f = 0; f < h.num_faces(); ++f) {
      samples.conservativeResize(samples.rows() + 1, 3);
      samples.row(samples.rows() - 1) = (h.V.row(h.F(f, 0)) + h.V.row(h.F(f, 1)) + h.V.row(h.F(f, 2))) / 3.0;
    }
  const auto hd = mesh::distance_stats(mesh::point_to_mesh_distances(samples, ulna));
  const Shape shell = sphere_shell(ulna, 0.0015, 0.002);
  std::printf("ulna fidelity: HACD (of the ulna decimated to 2000 faces) %zu hulls, hull face centres to bone: mean %.3f mm, p99 %.3f mm, max %.3f mm\n", hulls.size(), hd.mean_m * 1e3,
              hd.p99_m * 1e3, hd.max_m * 1e3);
  // The shell's spheres sit on the bone's vertices: their outside should be the 1.5 mm layer.
  const ShellFidelity f = shell_fidelity(ulna.V, mesh::vertex_normals(ulna), shell.centres_B, 0.0015, 0.0015);
  std::printf("ulna fidelity: sphere shell %lld spheres of 1.5 mm, 2 mm apart, against the 1.5 mm layer at the %d vertices: |deviation| mean %.3f mm, p99 %.3f mm, max %.3f mm "
              "(deepest valley %.3f mm), %.1f %% uncovered\n",
              static_cast<long long>(shell.centres_B.rows()), f.points, f.mean_abs_m * 1e3, f.p99_abs_m * 1e3, f.max_abs_m * 1e3, f.deepest_valley_m * 1e3, 100.0 * f.uncovered_fraction);
  // The sample's own shells, as simulate builds them (sim::Joint::shell_fidelity).
  const JointSpec spec = pipeline::load_joint_spec(std::string(ARTHRO_SOURCE_DIR) + "/samples/elbow/joint.yaml");
  Progress progress;
  const Joint joint = build_joint(spec, progress);
  for (std::size_t i = 0; i < joint.shell_fidelity.size(); ++i)
    if (const ShellFidelity& g = joint.shell_fidelity[i]; g.points > 0)
      std::printf("sample %s shell: %d spheres against its cartilage over the articular region (%d points): |deviation| mean %.3f mm, p99 %.3f mm, max %.3f mm, %.1f %% uncovered\n",
                  joint.model.bodies[i].name.c_str(), joint.shell_spheres[i], g.points, g.mean_abs_m * 1e3, g.p99_abs_m * 1e3, g.max_abs_m * 1e3, 100.0 * g.uncovered_fraction);
}

}  // namespace
}  // namespace arthro::sim

int main(int argc, char** argv) {
  using namespace arthro::sim;
  for (const auto& scene : scene_names()) benchmark::RegisterBenchmark(("scene/" + scene).c_str(), BM_scene, scene)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("chain20_over_humerus_mesh", BM_chain_over_humerus_mesh)->MinTime(2.0);
  benchmark::RegisterBenchmark("ulna_falling_on_humerus", BM_concave_body)->Arg(0)->Arg(1)->MinTime(2.0);
  benchmark::RegisterBenchmark("elbow_passive_sweep", BM_elbow_passive_sweep)->Unit(benchmark::kSecond)->Iterations(3);
  benchmark::Initialize(&argc, argv);
  report_fidelity();
  benchmark::RunSpecifiedBenchmarks();
  return 0;
}
