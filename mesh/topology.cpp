#include "mesh/topology.h"
#include "mesh/internal/half_edges.h"

#include <algorithm>
#include <array>
#include <numeric>

namespace arthro::mesh {

namespace internal {

// Sorted by (lo, hi, face) in linear time: counted out by `lo` in face order (so each bucket is
// already in face order), then each bucket stably sorted by `hi`, which takes a few steps on a
// mesh's few faces per vertex.
std::vector<HalfEdge> sorted_half_edges(const TriMesh& mesh) {
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  std::size_t nv = static_cast<std::size_t>(mesh.num_vertices());
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) nv = std::max(nv, static_cast<std::size_t>(mesh.F(static_cast<Eigen::Index>(f), k)) + 1);
  std::vector<std::size_t> offset(nv + 1, 0);
  const auto edge = [&](std::size_t f, int k, int& a, int& b) {
    a = mesh.F(static_cast<Eigen::Index>(f), k);
    b = mesh.F(static_cast<Eigen::Index>(f), (k + 1) % 3);
    return a != b;
  };
  int a = 0, b = 0;
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (edge(f, k, a, b)) ++offset[static_cast<std::size_t>(std::min(a, b)) + 1];
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  std::vector<HalfEdge> edges(offset[nv]);
  {
    std::vector<std::size_t> fill(offset.begin(), offset.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        if (edge(f, k, a, b)) edges[fill[static_cast<std::size_t>(std::min(a, b))]++] = {std::min(a, b), std::max(a, b), static_cast<int>(f), a < b};
  }
  const auto by_hi = [](const HalfEdge& x, const HalfEdge& y) { return x.hi < y.hi; };
  for (std::size_t v = 0; v < nv; ++v) {
    const auto first = edges.begin() + static_cast<std::ptrdiff_t>(offset[v]), last = edges.begin() + static_cast<std::ptrdiff_t>(offset[v + 1]);
    if (last - first > 32) {
      std::stable_sort(first, last, by_hi);
      continue;
    }
    for (auto i = first + 1; i < last; ++i)  // insertion sort: stable
      for (auto j = i; j > first && by_hi(*j, *(j - 1)); --j) std::iter_swap(j, j - 1);
  }
  return edges;
}

}  // namespace internal

using internal::HalfEdge;
using internal::sorted_half_edges;

namespace {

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

namespace {

// Components of the faces joined across the edges of `edges` (sorted half-edges).
std::vector<int> components_of(std::size_t nf, const std::vector<HalfEdge>& edges, int* count) {
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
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

// Compressed rows: row r holds items[offset[r] .. offset[r + 1]).
struct Rows {
  std::vector<std::size_t> offset;
  std::vector<int> items;
};

}  // namespace

std::vector<int> face_components(const TriMesh& mesh, int* count) {
  return components_of(static_cast<std::size_t>(mesh.num_faces()), sorted_half_edges(mesh), count);
}

Topology topology(const TriMesh& mesh) {
  Topology t;
  const auto nv = static_cast<std::size_t>(mesh.num_vertices());
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c) ++t.degenerate_faces;
  }
  const auto edges = sorted_half_edges(mesh);

  // The faces around each vertex (ascending, as faces are visited in order) ...
  Rows faces_of;
  faces_of.offset.assign(nv + 1, 0);
  const auto corner = [&](std::size_t f, int k) { return static_cast<std::size_t>(mesh.F(static_cast<Eigen::Index>(f), k)); };
  const auto repeats = [&](std::size_t f, int k) { return (k > 0 && corner(f, k) == corner(f, 0)) || (k > 1 && corner(f, k) == corner(f, 1)); };
  for (std::size_t f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      if (!repeats(f, k)) ++faces_of.offset[corner(f, k) + 1];
  std::partial_sum(faces_of.offset.begin(), faces_of.offset.end(), faces_of.offset.begin());
  faces_of.items.resize(faces_of.offset[nv]);
  {
    std::vector<std::size_t> fill(faces_of.offset.begin(), faces_of.offset.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        if (!repeats(f, k)) faces_of.items[fill[corner(f, k)]++] = static_cast<int>(f);
  }
  // ... and the face pairs joined at a two-face edge through it (its fans' links).
  std::vector<std::size_t> link_offset(nv + 1, 0);
  std::vector<std::size_t> two_face;  // index into edges of each two-face edge
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    const std::size_t n = j - i;
    if (n == 1) ++t.boundary_edges;
    else if (n > 2) ++t.non_manifold_edges;
    else if (edges[i].forward == edges[i + 1].forward) ++t.inconsistent_edges;
    if (n == 2) {
      two_face.push_back(i);
      ++link_offset[static_cast<std::size_t>(edges[i].lo) + 1];
      ++link_offset[static_cast<std::size_t>(edges[i].hi) + 1];
    }
    i = j;
  }
  std::partial_sum(link_offset.begin(), link_offset.end(), link_offset.begin());
  std::vector<std::pair<int, int>> links(link_offset[nv]);
  {
    std::vector<std::size_t> fill(link_offset.begin(), link_offset.end() - 1);
    for (const std::size_t i : two_face) {
      const std::pair<int, int> link{edges[i].face, edges[i + 1].face};
      links[fill[static_cast<std::size_t>(edges[i].lo)]++] = link;
      links[fill[static_cast<std::size_t>(edges[i].hi)]++] = link;
    }
  }
  std::vector<int> parent;
  for (std::size_t v = 0; v < nv; ++v) {
    const int* faces = faces_of.items.data() + faces_of.offset[v];
    const auto k = static_cast<int>(faces_of.offset[v + 1] - faces_of.offset[v]);
    if (k == 0) { ++t.isolated_vertices; continue; }
    parent.resize(static_cast<std::size_t>(k));
    std::iota(parent.begin(), parent.end(), 0);
    const auto local = [&](int face) { return static_cast<int>(std::lower_bound(faces, faces + k, face) - faces); };
    for (std::size_t l = link_offset[v]; l < link_offset[v + 1]; ++l) unite(parent, local(links[l].first), local(links[l].second));
    int fans = 0;
    for (int i = 0; i < k; ++i) if (find(parent, i) == i) ++fans;
    if (fans > 1) ++t.non_manifold_vertices;
  }
  int components = 0;
  components_of(nf, edges, &components);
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

TriMesh canonical_order(const TriMesh& mesh) {
  const Eigen::Index n = mesh.num_vertices();
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    for (int k = 0; k < 3; ++k)
      if (mesh.V(a, k) != mesh.V(b, k)) return mesh.V(a, k) < mesh.V(b, k);
    return false;
  });
  std::vector<int> new_index(static_cast<std::size_t>(n));
  TriMesh out;
  out.V.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int old = order[static_cast<std::size_t>(i)];
    new_index[static_cast<std::size_t>(old)] = static_cast<int>(i);
    out.V.row(i) = mesh.V.row(old);
  }
  std::vector<std::array<int, 3>> faces(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    std::array<int, 3> t{};
    for (int k = 0; k < 3; ++k) t[static_cast<std::size_t>(k)] = new_index[static_cast<std::size_t>(mesh.F(f, k))];
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    faces[static_cast<std::size_t>(f)] = t;
  }
  std::sort(faces.begin(), faces.end());
  out.F.resize(mesh.num_faces(), 3);
  for (std::size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) out.F(static_cast<Eigen::Index>(f), k) = faces[f][static_cast<std::size_t>(k)];
  return out;
}

}  // namespace arthro::mesh
