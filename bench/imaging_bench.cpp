// Marker detection on a pair of 12-megapixel photos (4000 x 3000): time per image, and the
// accuracy of the centres, of alpha and of the distortion against the rendered truth.
// Run: build/bench/imaging_bench
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>

#include "imaging/markers.h"
#include "imaging/triangle.h"
#include "support/synthetic_photo.h"

namespace arthro::imaging {
namespace {

test::MarkerScene scene(bool loaded) {
  test::MarkerScene s;
  s.width = 4000, s.height = 3000, s.focal_px = 4000;
  s.markers_C = {Eigen::Vector3d(-0.03, -0.12, 0.6), Eigen::Vector3d(0.03, -0.12, 0.62), Eigen::Vector3d(0.005, 0.15, 0.61)};
  s.normal_C = Eigen::Vector3d(0.1, 0, -1);
  s.blur_px = 2.5;
  s.noise_sigma = 5;
  if (loaded) {
    const Eigen::Vector3d pivot = 0.5 * (s.markers_C[0] + s.markers_C[1]);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d(0.1, 0.05, 1).normalized()).toRotationMatrix();
    s.markers_C[2] = pivot + R * (s.markers_C[2] - pivot);
    s.seed = 2;
  }
  return s;
}

struct Pair {
  std::string before, after;
  std::array<Eigen::Vector2d, 3> tb, ta;
};

const Pair& pair() {
  static const Pair p = [] {
    Pair q;
    const auto dir = std::filesystem::temp_directory_path() / "arthro_imaging_bench";
    std::filesystem::create_directories(dir);
    // JPEG, as cameras write them (PNG decoding alone takes about 0.2 s per 12 MP image).
    q.before = (dir / "before.jpg").string(), q.after = (dir / "after.jpg").string();
    q.tb = test::render_marker_photo(scene(false), q.before);
    q.ta = test::render_marker_photo(scene(true), q.after);
    return q;
  }();
  return p;
}

Markers ordered(const Detection& d) {
  std::vector<Eigen::Vector2d> c;
  for (const auto& b : d.markers) c.push_back(b.centre_px);
  return order_markers(c, LateralSide::left);
}

void BM_detect_pair_12mp(benchmark::State& state) {
  const Pair& p = pair();
  for (auto _ : state) {
    const Detection b = detect_markers(p.before, MarkerConfig{}), a = detect_markers(p.after, MarkerConfig{});
    benchmark::DoNotOptimize(b.markers.size() + a.markers.size());
  }
  const Markers b = ordered(detect_markers(p.before, MarkerConfig{})), a = ordered(detect_markers(p.after, MarkerConfig{}));
  double worst = 0;
  for (int i = 0; i < 3; ++i) worst = std::max({worst, (b[i] - p.tb[i]).norm(), (a[i] - p.ta[i]).norm()});
  const Laxity got = laxity(b, a), truth = laxity({p.tb[0], p.tb[1], p.tb[2]}, {p.ta[0], p.ta[1], p.ta[2]});
  state.counters["centre_err_px_max"] = worst;
  state.counters["alpha_err_deg"] = std::abs(got.before_measure.angles_deg[1] - truth.before_measure.angles_deg[1]);
  state.counters["distortion_err_deg"] = std::abs(got.alpha_distortion_deg - truth.alpha_distortion_deg);
}

}  // namespace
}  // namespace arthro::imaging

BENCHMARK(arthro::imaging::BM_detect_pair_12mp)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);
BENCHMARK_MAIN();
