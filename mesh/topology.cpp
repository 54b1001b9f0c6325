#include "mesh/topology.h"

#include <algorithm>
#include <numeric>

namespace arthro::mesh {

namespace {

struct HalfEdge {
  int lo, hi;   // sorted endpoints
  int face;
  bool forward; // traversed lo -> hi by its face
  bool operator<(const HalfEdge& o) const { return lo != o.lo ? lo < o.lo : (hi != o.hi ? hi < o.hi : face < o.face); }
};

std::vector<HalfEdge> sorted_half_edges(const TriMesh& mesh) {
  std::vector<HalfEdge> edges;
  edges.reserve(static_cast<std::size_t>(3 * mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      if (a == b) continue;
      edges.push_back({std::min(a, b), std::max(a, b), static_cast<int>(f), a < b});
    }
  std::sort(edges.begin(), edges.end());
  return edges;
}

int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) {
    parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    x = parent[static_cast<std::size_t>(x)];
  }
  return x;
}

void unite(std::vector<int>& parent, int a, int b) {
  a = find(parent, a);
  b = find(parent, b);
  if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
}

}  // namespace

std::vector<int> face_components(const TriMesh& mesh, int* count) {
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  const auto edges = sorted_half_edges(mesh);
  for (std::size_t i = 0; i + 1 < edges.size(); ++i)
    if (edges[i].lo == edges[i + 1].lo && edges[i].hi == edges[i + 1].hi) unite(parent, edges[i].face, edges[i + 1].face);
  std::vector<int> id(nf, -1), label(nf, -1);
  int next = 0;
  for (std::size_t f = 0; f < nf; ++f) {
    const auto root = static_cast<std::size_t>(find(parent, static_cast<int>(f)));
    if (label[root] < 0) label[root] = next++;
    id[f] = label[root];
  }
  if (count) *count = next;
  return id;
}

Topology topology(const TriMesh& mesh) {
  Topology t;
  const auto nv = static_cast<std::size_t>(mesh.num_vertices());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c) ++t.degenerate_faces;
  }
  const auto edges = sorted_half_edges(mesh);
  // Per vertex: union the faces around it that share an edge through it (its fans).
  std::vector<std::vector<int>> vertex_faces(nv);
  std::vector<bool> used(nv, false);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<std::size_t>(mesh.F(f, k));
      used[v] = true;
      if (vertex_faces[v].empty() || vertex_faces[v].back() != f) vertex_faces[v].push_back(static_cast<int>(f));
    }
  std::vector<std::vector<std::pair<int, int>>> vertex_links(nv);  // face pairs joined at an edge through v
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    const std::size_t n = j - i;
    if (n == 1) ++t.boundary_edges;
    else if (n > 2) ++t.non_manifold_edges;
    else if (edges[i].forward == edges[i + 1].forward) ++t.inconsistent_edges;
    if (n == 2) {
      vertex_links[static_cast<std::size_t>(edges[i].lo)].push_back({edges[i].face, edges[i + 1].face});
      vertex_links[static_cast<std::size_t>(edges[i].hi)].push_back({edges[i].face, edges[i + 1].face});
    }
    i = j;
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (!used[v]) { ++t.isolated_vertices; continue; }
    auto& faces = vertex_faces[v];
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    std::vector<int> parent(faces.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto local = [&](int face) { return static_cast<int>(std::lower_bound(faces.begin(), faces.end(), face) - faces.begin()); };
    for (auto [a, b] : vertex_links[v]) unite(parent, local(a), local(b));
    int fans = 0;
    for (std::size_t k = 0; k < parent.size(); ++k) if (find(parent, static_cast<int>(k)) == static_cast<int>(k)) ++fans;
    if (fans > 1) ++t.non_manifold_vertices;
  }
  int components = 0;
  face_components(mesh, &components);
  t.components = components;
  return t;
}

double signed_volume(const TriMesh& mesh) {
  double six_v = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

double surface_area(const TriMesh& mesh) {
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

TriMesh remove_unreferenced_vertices(const TriMesh& mesh) {
  std::vector<int> map(static_cast<std::size_t>(mesh.num_vertices()), -1);
  int next = 0;
  TriMesh out;
  out.F.resize(mesh.num_faces(), 3);
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int& m = map[static_cast<std::size_t>(mesh.F(f, k))];
      if (m < 0) m = next++;
      out.F(f, k) = m;
    }
  out.V.resize(next, 3);
  for (std::size_t v = 0; v < map.size(); ++v)
    if (map[v] >= 0) out.V.row(map[v]) = mesh.V.row(static_cast<Eigen::Index>(v));
  return out;
}

}  // namespace arthro::mesh
