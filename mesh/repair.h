#pragma once
// Mesh repair for reconstruction output: components, holes, non-manifold vertices,
// self-intersections and orientation, each fix counted.
#include <cstdint>
#include <map>
#include <string>

#include "common/progress.h"
#include "common/tri_mesh.h"

namespace arthro::mesh {

struct RepairConfig {
  /// Merge vertices closer than this [m] (0: only identical positions, which readers merge).
  double merge_tolerance_m = 0.0;
  /// Remove faces that repeat another face's three vertices (in any order).
  bool remove_duplicate_faces = true;
  /// Join border edges whose end points coincide when that keeps the mesh manifold.
  bool stitch_borders = true;
  /// Keep only the largest edge-connected component (true) or every component with at least
  /// `min_component_fraction` of the largest one's faces (false).
  bool keep_largest_component = true;
  double min_component_fraction = 0.05;
  /// Fill every hole (triangulate, refine, fair) whose boundary has at most this many edges.
  bool fill_holes = true;
  int max_hole_edges = 100000;
  /// Fair the filled patches (smooth continuation of the surrounding surface).
  bool fair_holes = true;
  bool remove_self_intersections = true;
  /// Closed components that overlap one another (intersecting shells, as CAD exports leave) are
  /// joined by a boolean union (CGAL corefinement) before local self-intersection removal.
  bool unite_overlapping_components = false;
  /// After hole filling, remove the components that enclose no volume (isolated facets and
  /// strips, which filling turns into two-sided sheets), except the largest component.
  bool remove_debris = true;

  template <class Visitor>
  void visit(Visitor& v) {
    v("merge_tolerance_m", merge_tolerance_m, "merge vertices closer than this [m]; 0 merges identical positions only", 0.0, 1.0);
    v("remove_duplicate_faces", remove_duplicate_faces, "remove faces repeating another face's vertices");
    v("stitch_borders", stitch_borders, "join coincident border edges where that keeps the mesh manifold");
    v("keep_largest_component", keep_largest_component, "keep only the largest connected component");
    v("min_component_fraction", min_component_fraction, "with keep_largest_component false: keep components with this fraction of the largest one's faces", 0.0, 1.0);
    v("fill_holes", fill_holes, "fill holes by triangulation, refinement and fairing");
    v("max_hole_edges", max_hole_edges, "holes with more boundary edges than this stay open", 3, 100000000);
    v("fair_holes", fair_holes, "fair filled holes so they continue the surrounding curvature");
    v("remove_self_intersections", remove_self_intersections, "remove self-intersecting faces and refill the gaps");
    v("unite_overlapping_components", unite_overlapping_components, "join closed components that overlap by a boolean union");
    v("remove_debris", remove_debris, "remove components enclosing no volume after hole filling (stray facets), except the largest");
  }
};

struct RepairResult {
  TriMesh mesh;
  /// What was fixed and how often, in the order the steps run: vertices_merged,
  /// degenerate_faces_removed, duplicate_faces_removed, borders_stitched, components_removed,
  /// non_manifold_vertices_split, holes_filled, hole_faces_added, debris_components_removed and
  /// debris_faces_removed (components enclosing no volume), components_united (overlapping
  /// closed components joined by union), self_intersections_removed,
  /// faces_reoriented (output faces that are input faces with the opposite orientation: every
  /// closed component bounds its volume from outside).
  /// Every key is present, zero when nothing was done.
  std::map<std::string, std::int64_t> fixes;
  std::int64_t holes_left_open = 0;
  std::int64_t self_intersections_left = 0;
};

/// Repairs `mesh` as far as the config allows and counts each fix; never throws for a mesh it
/// cannot fully repair (the result says what remains). Deterministic.
RepairResult repair_mesh(TriMesh mesh, const RepairConfig& config, Progress& progress);

}  // namespace arthro::mesh
