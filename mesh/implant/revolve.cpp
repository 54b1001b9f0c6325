#include "mesh/implant/revolve.h"

#include <cmath>

#include "mesh/topology.h"

namespace arthro::mesh::implant {

void orient_outward(TriMesh& mesh) {
  if (signed_volume(mesh) < 0) mesh.F.col(1).swap(mesh.F.col(2));
}

TriMesh sweep_strip(const std::vector<Eigen::Vector2d>& loop, double phi0, double phi1, int segments) {
  const int L = static_cast<int>(loop.size());
  const int n = L / 2;
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(L) * (segments + 1), 3);
  for (int j = 0; j <= segments; ++j) {
    const double phi = phi0 + (phi1 - phi0) * j / segments;
    for (int k = 0; k < L; ++k) m.V.row(static_cast<Eigen::Index>(j) * L + k) << loop[static_cast<std::size_t>(k)].x(), -loop[static_cast<std::size_t>(k)].y() * std::cos(phi), loop[static_cast<std::size_t>(k)].y() * std::sin(phi);
  }
  const auto at = [&](int j, int k) { return j * L + ((k % L) + L) % L; };
  std::vector<Eigen::Vector3i> faces;
  faces.reserve(static_cast<std::size_t>(2 * L * segments + 4 * n));
  for (int j = 0; j < segments; ++j)
    for (int k = 0; k < L; ++k) {
      faces.emplace_back(at(j, k), at(j + 1, k), at(j + 1, k + 1));
      faces.emplace_back(at(j, k), at(j + 1, k + 1), at(j, k + 1));
    }
  // End caps: quads between chain point i and its partner L-1-i.
  for (int i = 0; i + 1 < n; ++i) {
    const int a = i, b = i + 1, c = L - 2 - i, d = L - 1 - i;
    faces.emplace_back(at(0, a), at(0, b), at(0, c));
    faces.emplace_back(at(0, a), at(0, c), at(0, d));
    faces.emplace_back(at(segments, a), at(segments, c), at(segments, b));
    faces.emplace_back(at(segments, a), at(segments, d), at(segments, c));
  }
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  orient_outward(m);
  return m;
}

TriMesh revolve_about_z(const std::vector<Eigen::Vector2d>& profile, int segments) {
  const int P = static_cast<int>(profile.size());
  // Vertex ids: pole 0, rings of the inner points, pole last.
  const int rings = P - 2;
  TriMesh m;
  m.V.resize(2 + static_cast<Eigen::Index>(rings) * segments, 3);
  m.V.row(0) << 0, 0, profile.front().y();
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * M_PI * j / segments;
      const Eigen::Vector2d& p = profile[static_cast<std::size_t>(i + 1)];
      m.V.row(1 + static_cast<Eigen::Index>(i) * segments + j) << p.x() * std::cos(phi), p.x() * std::sin(phi), p.y();
    }
  const int last = 1 + rings * segments;
  m.V.row(last) << 0, 0, profile.back().y();
  const auto ring = [&](int i, int j) { return 1 + i * segments + (j % segments); };
  std::vector<Eigen::Vector3i> faces;
  for (int j = 0; j < segments; ++j) faces.emplace_back(0, ring(0, j + 1), ring(0, j));
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      faces.emplace_back(ring(i, j), ring(i, j + 1), ring(i + 1, j + 1));
      faces.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i + 1, j));
    }
  for (int j = 0; j < segments; ++j) faces.emplace_back(last, ring(rings - 1, j), ring(rings - 1, j + 1));
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) m.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();
  orient_outward(m);
  return m;
}

}  // namespace arthro::mesh::implant
