#include "mesh/internal/cgal_mesh.h"

#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Random.h>

namespace arthro::mesh::internal {

namespace PMP = CGAL::Polygon_mesh_processing;

SurfaceMesh to_surface_mesh(const TriMesh& mesh, std::size_t* duplicated_vertices) {
  if (duplicated_vertices) *duplicated_vertices = 0;
  SurfaceMesh out;
  out.reserve(static_cast<SurfaceMesh::size_type>(mesh.num_vertices()), static_cast<SurfaceMesh::size_type>(3 * mesh.num_faces() / 2),
              static_cast<SurfaceMesh::size_type>(mesh.num_faces()));
  std::vector<SurfaceMesh::Vertex_index> vertex(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v)
    vertex[static_cast<std::size_t>(v)] = out.add_vertex(Point(mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2)));
  bool direct = true;
  for (Eigen::Index f = 0; f < mesh.num_faces() && direct; ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c) { direct = false; break; }
    direct = out.add_face(vertex[static_cast<std::size_t>(a)], vertex[static_cast<std::size_t>(b)], vertex[static_cast<std::size_t>(c)]) !=
             SurfaceMesh::null_face();
  }
  if (direct) return out;

  // Not a valid polygon mesh as given: orient it as a soup, duplicating vertices where needed.
  std::vector<Point> points(static_cast<std::size_t>(mesh.num_vertices()));
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) points[static_cast<std::size_t>(v)] = Point(mesh.V(v, 0), mesh.V(v, 1), mesh.V(v, 2));
  std::vector<std::vector<std::size_t>> polygons;
  polygons.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    const std::size_t a = static_cast<std::size_t>(mesh.F(f, 0)), b = static_cast<std::size_t>(mesh.F(f, 1)), c = static_cast<std::size_t>(mesh.F(f, 2));
    if (a == b || b == c || a == c) continue;  // a degenerate index triple has no surface
    polygons.push_back({a, b, c});
  }
  const std::size_t before = points.size();
  PMP::orient_polygon_soup(points, polygons);
  if (duplicated_vertices) *duplicated_vertices = points.size() - before;
  SurfaceMesh soup;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, soup);
  return soup;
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
