#include "mesh/internal/cgal_mesh.h"

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Random.h>

namespace arthro::mesh::internal {

namespace PMP = CGAL::Polygon_mesh_processing;

namespace {

// The Surface_mesh of the faces F over the vertices V; `release` (null, or V itself) is freed
// once the points are in, and V is not read after that.
SurfaceMesh surface_mesh_of(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, Eigen::MatrixX3d* release, std::size_t* duplicated_vertices) {
  if (duplicated_vertices) *duplicated_vertices = 0;
  const auto nv = static_cast<std::size_t>(V.rows());
  SurfaceMesh out;
  out.reserve(static_cast<SurfaceMesh::size_type>(nv), static_cast<SurfaceMesh::size_type>(3 * F.rows() / 2), static_cast<SurfaceMesh::size_type>(F.rows()));
  std::vector<SurfaceMesh::Vertex_index> vertex(nv);
  for (std::size_t v = 0; v < nv; ++v) {
    const auto r = static_cast<Eigen::Index>(v);
    vertex[v] = out.add_vertex(Point(V(r, 0), V(r, 1), V(r, 2)));
  }
  if (release) *release = Eigen::MatrixX3d();
  bool direct = true;
  for (Eigen::Index f = 0; f < F.rows() && direct; ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    if (a == b || b == c || a == c) { direct = false; break; }
    direct = out.add_face(vertex[static_cast<std::size_t>(a)], vertex[static_cast<std::size_t>(b)], vertex[static_cast<std::size_t>(c)]) !=
             SurfaceMesh::null_face();
  }
  if (direct) return out;

  // Not a valid polygon mesh as given: orient it as a soup, duplicating vertices where needed
  // (the points from the vertices added above: the same values).
  std::vector<Point> points(nv);
  for (std::size_t v = 0; v < nv; ++v) points[v] = out.point(vertex[v]);
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(static_cast<std::size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const std::size_t a = static_cast<std::size_t>(F(f, 0)), b = static_cast<std::size_t>(F(f, 1)), c = static_cast<std::size_t>(F(f, 2));
    if (a == b || b == c || a == c) continue;  // a degenerate index triple has no surface
    polygons.push_back({a, b, c});
  }
  out = SurfaceMesh();
  const std::size_t before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  if (duplicated_vertices) *duplicated_vertices = points.size() - before;
  SurfaceMesh soup;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, soup);
  return soup;
}

}  // namespace

SurfaceMesh to_surface_mesh(const TriMesh& mesh, std::size_t* duplicated_vertices) {
  return surface_mesh_of(mesh.V, mesh.F, nullptr, duplicated_vertices);
}

SurfaceMesh to_surface_mesh(TriMesh&& mesh, std::size_t* duplicated_vertices) {
  SurfaceMesh out = surface_mesh_of(mesh.V, mesh.F, &mesh.V, duplicated_vertices);
  mesh = TriMesh{};
  return out;
}

void seed_cgal_random(unsigned seed) { CGAL::get_default_random() = CGAL::Random(seed); }

TriMesh to_tri_mesh(const SurfaceMesh& mesh) {
  TriMesh out;
  out.V.resize(static_cast<Eigen::Index>(mesh.number_of_vertices()), 3);
  std::vector<int> index(mesh.num_vertices(), -1);
  int next = 0;
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    out.V.row(next) << p.x(), p.y(), p.z();
    index[v.idx()] = next++;
  }
  out.F.resize(static_cast<Eigen::Index>(mesh.number_of_faces()), 3);
  Eigen::Index f = 0;
  for (auto face : mesh.faces()) {
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(face), mesh)) {
      if (k < 3) out.F(f, k) = index[v.idx()];
      ++k;
    }
    ++f;
  }
  return out;
}

}  // namespace arthro::mesh::internal
