#include "export/overhang.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "common/error.h"

namespace arthro::exporter {

namespace {

int find(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
  return i;
}

}  // namespace

OverhangCheck check_overhangs(const TriMesh& mesh, const Eigen::Vector3d& up_in, double max_overhang_rad, int max_regions, double plate_tolerance_m) {
  if (!up_in.allFinite() || !(up_in.norm() > 0)) throw InputError("overhang check: the build direction must be a non-zero vector");
  if (!(max_overhang_rad > 0 && max_overhang_rad < M_PI / 2)) throw InputError("overhang check: the overhang limit must be in (0, 90) deg");
  OverhangCheck out;
  out.up = up_in.normalized();
  out.max_overhang_rad = max_overhang_rad;
  const Eigen::Index nf = mesh.num_faces();
  if (nf == 0) return out;
  const Eigen::VectorXd height = mesh.V * out.up;
  const double lowest = height.minCoeff();
  // A downward face whose plane is within the limit of the horizontal: n . up < -cos(limit).
  const double threshold = -std::cos(max_overhang_rad);
  std::vector<char> over(static_cast<std::size_t>(nf), 0);
  std::vector<double> area(static_cast<std::size_t>(nf), 0.0), flat(static_cast<std::size_t>(nf), 0.0);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    const Eigen::Vector3d n = (b - a).cross(c - a);
    const double twice = n.norm();
    if (!(twice > 0)) continue;
    const double down = n.dot(out.up) / twice;
    const double top = std::max({height(mesh.F(f, 0)), height(mesh.F(f, 1)), height(mesh.F(f, 2))});
    if (down < threshold && top > lowest + plate_tolerance_m) {
      const auto u = static_cast<std::size_t>(f);
      over[u] = 1;
      area[u] = twice / 2;
      flat[u] = std::acos(std::min(1.0, -down));  // angle of the plane from the horizontal
    }
  }
  // Regions: overhang faces joined across shared edges.
  std::vector<int> parent(static_cast<std::size_t>(nf));
  std::iota(parent.begin(), parent.end(), 0);
  std::map<std::pair<int, int>, int> edge_face;
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (!over[static_cast<std::size_t>(f)]) continue;
    for (int k = 0; k < 3; ++k) {
      const int i = mesh.F(f, k), j = mesh.F(f, (k + 1) % 3);
      const auto key = std::minmax(i, j);
      const auto [it, fresh] = edge_face.emplace(key, static_cast<int>(f));
      if (!fresh) parent[static_cast<std::size_t>(find(parent, static_cast<int>(f)))] = find(parent, it->second);
    }
  }
  std::map<int, OverhangRegion> by_root;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const auto u = static_cast<std::size_t>(f);
    if (!over[u]) continue;
    OverhangRegion& r = by_root[find(parent, static_cast<int>(f))];
    if (r.faces == 0 || flat[u] < r.flattest_rad) {
      r.flattest_rad = flat[u];
      r.p_m = (mesh.V.row(mesh.F(f, 0)) + mesh.V.row(mesh.F(f, 1)) + mesh.V.row(mesh.F(f, 2))).transpose() / 3.0;
    }
    ++r.faces;
    r.area_m2 += area[u];
    out.area_m2 += area[u];
  }
  for (auto& [root, r] : by_root) out.regions.push_back(r);
  std::stable_sort(out.regions.begin(), out.regions.end(), [](const auto& a, const auto& b) { return a.area_m2 > b.area_m2; });
  out.region_count = static_cast<std::int64_t>(out.regions.size());
  if (static_cast<int>(out.regions.size()) > max_regions) out.regions.resize(static_cast<std::size_t>(std::max(0, max_regions)));
  return out;
}

}  // namespace arthro::exporter
