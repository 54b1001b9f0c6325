#include "mesh/repair.h"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <algorithm>

#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh {

namespace PMP = CGAL::Polygon_mesh_processing;
using internal::SurfaceMesh;

namespace {

std::int64_t count_self_intersections(const SurfaceMesh& mesh) {
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  PMP::self_intersections(mesh, std::back_inserter(pairs));
  return static_cast<std::int64_t>(pairs.size());
}

std::vector<SurfaceMesh::Halfedge_index> border_cycles(const SurfaceMesh& mesh) {
  std::vector<SurfaceMesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(mesh, std::back_inserter(cycles));
  return cycles;
}

std::size_t cycle_length(const SurfaceMesh& mesh, SurfaceMesh::Halfedge_index h) {
  std::size_t n = 0;
  for (auto it : CGAL::halfedges_around_face(h, mesh)) { (void)it; ++n; }
  return n;
}

}  // namespace

RepairResult repair_mesh(const TriMesh& input, const RepairConfig& config, Progress& progress) {
  internal::seed_cgal_random();
  RepairResult result;
  for (const char* key : {"degenerate_faces_removed", "components_removed", "non_manifold_vertices_split", "holes_filled",
                          "hole_faces_added", "self_intersections_removed", "orientation_reversed"})
    result.fixes[key] = 0;

  auto step = progress.step("repair");
  std::size_t split = 0;
  SurfaceMesh mesh = internal::to_surface_mesh(input, &split);
  result.fixes["non_manifold_vertices_split"] += static_cast<std::int64_t>(split);

  {
    const auto before = mesh.number_of_faces();
    PMP::remove_degenerate_faces(mesh);
    mesh.collect_garbage();
    result.fixes["degenerate_faces_removed"] = static_cast<std::int64_t>(before) - static_cast<std::int64_t>(mesh.number_of_faces());
  }
  {
    std::size_t removed = 0;
    if (config.keep_largest_component) {
      removed = PMP::keep_largest_connected_components(mesh, 1);
    } else {
      // One labelling gives both the component sizes and the largest one.
      auto fcc = mesh.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:cc", 0).first;
      const std::size_t components = PMP::connected_components(mesh, fcc);
      std::vector<std::size_t> size(components, 0);
      for (auto f : mesh.faces()) ++size[fcc[f]];
      mesh.remove_property_map(fcc);
      if (components > 1) {
        const std::size_t largest = *std::max_element(size.begin(), size.end());
        const auto threshold = static_cast<std::size_t>(std::ceil(config.min_component_fraction * static_cast<double>(largest)));
        removed = PMP::keep_large_connected_components(mesh, std::max<std::size_t>(threshold, 1));
      }
    }
    mesh.collect_garbage();
    result.fixes["components_removed"] = static_cast<std::int64_t>(removed);
  }
  result.fixes["non_manifold_vertices_split"] += static_cast<std::int64_t>(PMP::duplicate_non_manifold_vertices(mesh));

  if (config.fill_holes) {
    // Holes are filled smallest first, so a large open end does not swallow small ones.
    auto cycles = border_cycles(mesh);
    std::sort(cycles.begin(), cycles.end(), [&](auto a, auto b) {
      const auto la = cycle_length(mesh, a), lb = cycle_length(mesh, b);
      return la != lb ? la < lb : a < b;
    });
    for (auto h : cycles) {
      if (cycle_length(mesh, h) > static_cast<std::size_t>(config.max_hole_edges)) continue;
      std::vector<SurfaceMesh::Face_index> faces;
      std::vector<SurfaceMesh::Vertex_index> vertices;
      if (config.fair_holes) {
        const auto [ok, f, v] = PMP::triangulate_refine_and_fair_hole(mesh, h, std::back_inserter(faces), std::back_inserter(vertices));
        (void)f; (void)v;
        if (!ok) progress.warn("hole fairing failed for one hole; it was triangulated and refined without fairing");
      } else {
        PMP::triangulate_and_refine_hole(mesh, h, std::back_inserter(faces), std::back_inserter(vertices));
      }
      if (faces.empty()) continue;
      ++result.fixes["holes_filled"];
      result.fixes["hole_faces_added"] += static_cast<std::int64_t>(faces.size());
    }
  }

  if (config.remove_self_intersections) {
    const std::int64_t before = count_self_intersections(mesh);
    if (before > 0) {
      PMP::experimental::remove_self_intersections(mesh);
      mesh.collect_garbage();
      const std::int64_t after = count_self_intersections(mesh);
      result.fixes["self_intersections_removed"] = before - after;
      result.self_intersections_left = after;
    }
  } else {
    result.self_intersections_left = count_self_intersections(mesh);
  }

  if (CGAL::is_closed(mesh) && !PMP::is_outward_oriented(mesh)) {
    PMP::reverse_face_orientations(mesh);
    result.fixes["orientation_reversed"] = 1;
  }
  result.holes_left_open = static_cast<std::int64_t>(border_cycles(mesh).size());
  result.mesh = internal::to_tri_mesh(mesh);
  return result;
}

}  // namespace arthro::mesh
