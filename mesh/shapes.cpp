#include "mesh/shapes.h"

#include <cmath>
#include <map>
#include <vector>

namespace arthro::mesh {

TriMesh sphere(double radius, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                                    {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                                    {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(v.size() - 1);
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f.swap(next);
  }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = radius * v[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

TriMesh ellipsoid(double a, double b, double c, int levels) {
  TriMesh m = sphere(1.0, levels);
  m.V.col(0) *= a;
  m.V.col(1) *= b;
  m.V.col(2) *= c;
  return m;
}

TriMesh torus(double R, double r, int n, int m) {
  TriMesh out;
  out.V.resize(n * m, 3);
  out.F.resize(2 * n * m, 3);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, w = 2 * M_PI * j / m;
      out.V.row(i * m + j) << (R + r * std::cos(w)) * std::cos(u), (R + r * std::cos(w)) * std::sin(u), r * std::sin(w);
    }
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = i * m + j, b = ((i + 1) % n) * m + j, c = ((i + 1) % n) * m + (j + 1) % m, d = i * m + (j + 1) % m;
      out.F.row(f++) << a, b, c;
      out.F.row(f++) << a, c, d;
    }
  return out;
}

TriMesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriMesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()), (i & 4 ? hi.z() : lo.z());
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}

TriMesh cylinder(double radius, double half_length, int segments, int rings) {
  TriMesh m;
  m.V.resize(segments * rings + 2, 3);
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * M_PI * k / segments;
      m.V.row(r * segments + k) << radius * std::cos(a), radius * std::sin(a), -half_length + 2 * half_length * r / (rings - 1);
    }
  const int bottom = segments * rings, top = bottom + 1;
  m.V.row(bottom) << 0, 0, -half_length;
  m.V.row(top) << 0, 0, half_length;
  std::vector<Eigen::Vector3i> f;
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const int a = r * segments + k, b = r * segments + (k + 1) % segments, c = a + segments, d = b + segments;
      f.push_back({a, b, d});
      f.push_back({a, d, c});
    }
  for (int k = 0; k < segments; ++k) {
    f.push_back({bottom, (k + 1) % segments, k});
    f.push_back({top, (rings - 1) * segments + k, (rings - 1) * segments + (k + 1) % segments});
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

TriMesh trough(double radius, double half_length, int segments, int rings) {
  TriMesh m;
  m.V.resize((segments + 1) * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k <= segments; ++k) {
      const double a = M_PI + M_PI * k / segments;
      m.V.row(r * (segments + 1) + k) << radius * std::cos(a), radius * std::sin(a), -half_length + 2 * half_length * r / (rings - 1);
    }
  std::vector<Eigen::Vector3i> f;
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < segments; ++k) {
      const int a = r * (segments + 1) + k, b = a + 1, c = a + segments + 1, d = c + 1;
      f.push_back({a, d, b});
      f.push_back({a, c, d});
    }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

TriMesh bowl(double radius, int levels) {
  const TriMesh s = sphere(radius, levels);
  std::vector<int> index(static_cast<std::size_t>(s.num_vertices()), -1);
  std::vector<Eigen::Vector3i> f;
  std::vector<Eigen::Vector3d> v;
  for (Eigen::Index i = 0; i < s.num_faces(); ++i) {
    const double y = s.V(s.F(i, 0), 1) + s.V(s.F(i, 1), 1) + s.V(s.F(i, 2), 1);
    if (y > 0) continue;
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      int& at = index[static_cast<std::size_t>(s.F(i, k))];
      if (at < 0) at = static_cast<int>(v.size()), v.push_back(s.V.row(s.F(i, k)).transpose());
      tri[k] = at;
    }
    f.push_back({tri[0], tri[2], tri[1]});  // turned inwards
  }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) m.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i) m.F.row(static_cast<Eigen::Index>(i)) = f[i].transpose();
  return m;
}

}  // namespace arthro::mesh
