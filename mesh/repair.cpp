#include "mesh/repair.h"
#include "mesh/boolean.h"

#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <cstring>

#include "common/error.h"
#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/internal/half_edges.h"
#include "mesh/internal/self_intersections.h"
#include "mesh/internal/hash.h"
#include "mesh/topology.h"

namespace arthro::mesh {

namespace PMP = CGAL::Polygon_mesh_processing;
using internal::SurfaceMesh;

namespace {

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

// Merges vertices closer than `tolerance` into the lowest-numbered one of their cluster (so the
// result does not depend on hashing order) and returns how many were merged. Vertices are
// bucketed in a grid of cells four tolerances wide, sorted by cell; a vertex is compared with
// the others of its cell and with those of the neighbouring cells whose faces it lies within
// `tolerance` of (a close pair in two cells is always found that way, and most vertices need no
// neighbour at all).
std::int64_t merge_close_vertices(TriMesh& mesh, double tolerance) {
  const auto n = static_cast<std::size_t>(mesh.num_vertices());
  if (n == 0 || !(tolerance > 0)) return 0;
  const double cell = 4 * tolerance;
  using Cell = std::array<std::int64_t, 3>;
  std::vector<std::pair<Cell, std::uint32_t>> bucket(n);
  for (std::size_t v = 0; v < n; ++v) {
    const auto i = static_cast<Eigen::Index>(v);
    bucket[v] = {{static_cast<std::int64_t>(std::floor(mesh.V(i, 0) / cell)), static_cast<std::int64_t>(std::floor(mesh.V(i, 1) / cell)),
                  static_cast<std::int64_t>(std::floor(mesh.V(i, 2) / cell))},
                 static_cast<std::uint32_t>(v)};
  }
  std::sort(bucket.begin(), bucket.end());
  // Occupied cells in sorted order, each with its [begin, end) in `bucket`.
  std::vector<Cell> cells;
  std::vector<std::size_t> begin;
  for (std::size_t i = 0; i < n; ++i)
    if (i == 0 || bucket[i].first != bucket[i - 1].first) cells.push_back(bucket[i].first), begin.push_back(i);
  begin.push_back(n);
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](std::size_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  const double tol2 = tolerance * tolerance;
  const auto try_unite = [&](std::size_t v, std::size_t w) {
    if ((mesh.V.row(static_cast<Eigen::Index>(v)) - mesh.V.row(static_cast<Eigen::Index>(w))).squaredNorm() >= tol2) return;
    const std::size_t a = find(v), b = find(w);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  };
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (std::size_t i = begin[c]; i < begin[c + 1]; ++i) {
      const std::size_t v = bucket[i].second;
      for (std::size_t j = i + 1; j < begin[c + 1]; ++j) try_unite(v, bucket[j].second);
      // Per axis, the neighbouring cells within reach: -1 if near the low face, +1 if near the high one.
      std::array<std::array<int, 2>, 3> reach{};
      std::array<int, 3> count{};
      for (int k = 0; k < 3; ++k) {
        const double x = mesh.V(static_cast<Eigen::Index>(v), k);
        const double lo = static_cast<double>(cells[c][k]) * cell;
        count[k] = 1;
        reach[k][0] = 0;
        if (x - lo < tolerance) reach[k][count[k]++] = -1;
        else if (lo + cell - x < tolerance) reach[k][count[k]++] = 1;
      }
      for (int a = 0; a < count[0]; ++a)
        for (int b = 0; b < count[1]; ++b)
          for (int d = 0; d < count[2]; ++d) {
            if (a == 0 && b == 0 && d == 0) continue;
            const Cell other{cells[c][0] + reach[0][a], cells[c][1] + reach[1][b], cells[c][2] + reach[2][d]};
            const auto it = std::lower_bound(cells.begin(), cells.end(), other);
            if (it == cells.end() || *it != other) continue;
            const auto o = static_cast<std::size_t>(it - cells.begin());
            for (std::size_t j = begin[o]; j < begin[o + 1]; ++j) try_unite(v, bucket[j].second);
          }
    }
  }
  std::int64_t merged = 0;
  for (std::size_t v = 0; v < n; ++v) merged += find(v) != v;
  if (merged == 0) return 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) mesh.F(f, k) = static_cast<int>(find(static_cast<std::size_t>(mesh.F(f, k))));
  mesh = remove_unreferenced_vertices(mesh);
  return merged;
}

// Removes faces repeating an index and faces whose three vertices another face already uses;
// returns {degenerate, duplicate} counts.
std::pair<std::int64_t, std::int64_t> remove_repeated_faces(TriMesh& mesh, bool duplicates) {
  const auto n = static_cast<std::size_t>(mesh.num_faces());
  std::vector<char> keep(n, 1);
  std::int64_t degenerate = 0, duplicate = 0;
  std::vector<std::pair<std::array<int, 3>, std::uint32_t>> keys;
  keys.reserve(n);
  for (std::size_t f = 0; f < n; ++f) {
    const auto i = static_cast<Eigen::Index>(f);
    std::array<int, 3> key{mesh.F(i, 0), mesh.F(i, 1), mesh.F(i, 2)};
    if (key[0] == key[1] || key[1] == key[2] || key[0] == key[2]) {
      ++degenerate;
      keep[f] = 0;
      continue;
    }
    std::sort(key.begin(), key.end());
    keys.emplace_back(key, static_cast<std::uint32_t>(f));
  }
  if (duplicates) {
    // Sorted by (vertices, face): the first face of each run is the one kept.
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 1; i < keys.size(); ++i)
      if (keys[i].first == keys[i - 1].first) {
        keep[keys[i].second] = 0;
        ++duplicate;
      }
  }
  if (degenerate + duplicate > 0) {
    Eigen::MatrixX3i F(static_cast<Eigen::Index>(n) - degenerate - duplicate, 3);
    Eigen::Index out = 0;
    for (std::size_t f = 0; f < n; ++f)
      if (keep[f]) F.row(out++) = mesh.F.row(static_cast<Eigen::Index>(f));
    mesh.F = F;
  }
  return {degenerate, duplicate};
}

// Each face of `m` as a 64-bit hash of its corners sorted lexicographically whose lowest bit is
// replaced by the parity of the sorting permutation, sorted. (A hash collision could only
// miscount the statistic below; faces on the same three corners were removed before.)
using FaceKeys = std::vector<std::uint64_t>;
FaceKeys face_keys(const TriMesh& m) {
  FaceKeys keys(static_cast<std::size_t>(m.num_faces()));
  parallel_for(keys.size(), [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const auto f = static_cast<Eigen::Index>(i);
      std::array<std::array<double, 3>, 3> c;
      for (int k = 0; k < 3; ++k) c[static_cast<std::size_t>(k)] = {m.V(m.F(f, k), 0), m.V(m.F(f, k), 1), m.V(m.F(f, k), 2)};
      bool odd = false;
      for (int a = 0; a < 2; ++a)
        for (int j = 0; j < 2 - a; ++j)
          if (c[static_cast<std::size_t>(j + 1)] < c[static_cast<std::size_t>(j)]) {
            std::swap(c[static_cast<std::size_t>(j)], c[static_cast<std::size_t>(j + 1)]);
            odd = !odd;
          }
      std::uint64_t h = internal::kHashSeed;
      for (const auto& p : c)
        for (const double v : p) h = internal::hash_mix(h, v);
      keys[i] = (h & ~std::uint64_t{1}) | (odd ? 1 : 0);
    }
  });
  std::sort(keys.begin(), keys.end());
  return keys;
}

// Faces of `after` that were faces of the mesh `before` was keyed from (same three corner
// positions) with the opposite orientation: what the repair's orientation steps flipped,
// whatever else they renumbered.
std::int64_t count_flipped_faces(const FaceKeys& before, const TriMesh& after) {
  std::int64_t flipped = 0;
  std::size_t i = 0;
  for (const std::uint64_t key : face_keys(after)) {
    const std::uint64_t opposite = key ^ 1;
    while (i < before.size() && before[i] < opposite) ++i;
    if (i < before.size() && before[i] == opposite) ++flipped;
  }
  return flipped;
}

// Orients the faces of `mesh` consistently across every two-face edge by breadth-first
// propagation from the lowest-numbered face of each component. Returns false, leaving `mesh` as
// it was, when an edge has more than two faces or a component cannot be oriented (Möbius): CGAL's
// polygon-soup orientation handles those. Much faster than it on large, merely flipped meshes.
bool orient_consistently(TriMesh& mesh) {
  const auto nf = static_cast<std::size_t>(mesh.num_faces());
  const std::vector<internal::HalfEdge> halves = internal::sorted_half_edges(mesh);
  // Face adjacency in compressed rows; `same_way` says the two faces traverse the edge the same
  // way, i.e. one of them must flip relative to the other.
  std::vector<std::size_t> offset(nf + 1, 0);
  std::vector<std::size_t> pairs;
  for (std::size_t i = 0; i < halves.size();) {
    std::size_t j = i;
    while (j < halves.size() && halves[j].lo == halves[i].lo && halves[j].hi == halves[i].hi) ++j;
    if (j - i > 2) return false;
    if (j - i == 2) {
      pairs.push_back(i);
      ++offset[static_cast<std::size_t>(halves[i].face) + 1];
      ++offset[static_cast<std::size_t>(halves[i + 1].face) + 1];
    }
    i = j;
  }
  std::partial_sum(offset.begin(), offset.end(), offset.begin());
  std::vector<std::pair<int, bool>> neighbour(offset[nf]);
  {
    std::vector<std::size_t> fill(offset.begin(), offset.end() - 1);
    for (const std::size_t i : pairs) {
      const bool same_way = halves[i].forward == halves[i + 1].forward;
      neighbour[fill[static_cast<std::size_t>(halves[i].face)]++] = {halves[i + 1].face, same_way};
      neighbour[fill[static_cast<std::size_t>(halves[i + 1].face)]++] = {halves[i].face, same_way};
    }
  }
  std::vector<signed char> flip(nf, -1);  // -1 unvisited, 0 keep, 1 flip
  std::vector<int> queue;
  for (std::size_t seed = 0; seed < nf; ++seed) {
    if (flip[seed] >= 0) continue;
    flip[seed] = 0;
    queue.assign(1, static_cast<int>(seed));
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const auto f = static_cast<std::size_t>(queue[q]);
      for (std::size_t n = offset[f]; n < offset[f + 1]; ++n) {
        const auto g = static_cast<std::size_t>(neighbour[n].first);
        const signed char want = static_cast<signed char>(flip[f] ^ (neighbour[n].second ? 1 : 0));
        if (flip[g] < 0) {
          flip[g] = want;
          queue.push_back(static_cast<int>(g));
        } else if (flip[g] != want) {
          return false;  // not orientable
        }
      }
    }
  }
  for (std::size_t f = 0; f < nf; ++f)
    if (flip[f] == 1) std::swap(mesh.F(static_cast<Eigen::Index>(f), 1), mesh.F(static_cast<Eigen::Index>(f), 2));
  return true;
}

// Joins the closed components of `mesh` that intersect one another by boolean union, keeping
// the others as they are; returns how many unions were made. Components that intersect
// themselves (corefinement cannot take them) are left to the local removal that follows.
std::int64_t unite_overlapping_components(SurfaceMesh& mesh, Progress& progress) {
  std::vector<SurfaceMesh> parts;
  PMP::split_connected_components(mesh, parts);
  if (parts.size() < 2 || parts.size() > 1000) return 0;
  std::vector<SurfaceMesh> bodies, rest;
  for (auto& part : parts) {
    if (internal::count_self_intersections(part) == 0 && PMP::does_bound_a_volume(part)) bodies.push_back(std::move(part));
    else rest.push_back(std::move(part));
  }
  std::int64_t unions = 0;
  // Greedy: each body is united with every earlier body it intersects.
  std::vector<SurfaceMesh> merged;
  for (auto& body : bodies) {
    for (std::size_t i = 0; i < merged.size();) {
      if (!PMP::do_intersect(merged[i], body)) {
        ++i;
        continue;
      }
      SurfaceMesh united;
      bool ok = false;
      try {
        ok = PMP::corefine_and_compute_union(merged[i], body, united);
      } catch (const std::exception&) {
        ok = false;
      }
      if (!ok) {
        progress.warn("the union of two overlapping components failed; their intersection is left to local removal");
        ++i;
        continue;
      }
      body = std::move(united);
      merged.erase(merged.begin() + static_cast<std::ptrdiff_t>(i));
      ++unions;
    }
    merged.push_back(std::move(body));
  }
  if (unions == 0) return 0;
  SurfaceMesh out;
  for (const auto& m : merged) out.join(m);
  for (const auto& m : rest) out.join(m);
  mesh = std::move(out);
  return unions;
}

// Removes the components that enclose no volume (isolated facets and strips, which hole
// filling turns into two-sided sheets) other than the largest component; returns how many
// components and faces went.
std::pair<std::int64_t, std::int64_t> remove_debris(SurfaceMesh& mesh) {
  if (mesh.number_of_faces() == 0) return {0, 0};
  auto fcc = mesh.add_property_map<SurfaceMesh::Face_index, std::size_t>("f:debris", 0).first;
  const std::size_t components = PMP::connected_components(mesh, fcc);
  if (components < 2) {
    mesh.remove_property_map(fcc);
    return {0, 0};
  }
  std::vector<double> volume(components, 0.0);
  std::vector<std::int64_t> faces(components, 0);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    const Eigen::Vector3d x(p.x(), p.y(), p.z());
    lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  }
  for (auto f : mesh.faces()) {
    Eigen::Vector3d c[3];
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      const auto& p = mesh.point(v);
      c[k++] = Eigen::Vector3d(p.x(), p.y(), p.z()) - lo;  // relative to a corner: less cancellation
    }
    volume[fcc[f]] += c[0].dot(c[1].cross(c[2])) / 6.0;
    ++faces[fcc[f]];
  }
  // "No volume": below a billionth of the bounding box's diagonal cubed (a two-sided sheet's
  // sides cancel to rounding).
  const double tiny = 1e-9 * std::pow((hi - lo).norm(), 3);
  std::size_t largest = 0;
  for (std::size_t c = 1; c < components; ++c)
    if (std::abs(volume[c]) > std::abs(volume[largest]) || (std::abs(volume[c]) == std::abs(volume[largest]) && faces[c] > faces[largest])) largest = c;
  std::vector<std::size_t> debris;
  std::int64_t removed_faces = 0;
  for (std::size_t c = 0; c < components; ++c)
    if (c != largest && std::abs(volume[c]) <= tiny) debris.push_back(c), removed_faces += faces[c];
  if (!debris.empty()) PMP::remove_connected_components(mesh, debris, fcc);
  mesh.remove_property_map(fcc);
  mesh.collect_garbage();
  return {static_cast<std::int64_t>(debris.size()), removed_faces};
}

}  // namespace

RepairResult repair_mesh(TriMesh input, const RepairConfig& config, Progress& progress) {
  internal::seed_cgal_random();
  RepairResult result;
  for (const char* key : {"vertices_merged", "degenerate_faces_removed", "duplicate_faces_removed", "borders_stitched", "components_removed",
                          "non_manifold_vertices_split", "holes_filled", "hole_faces_added", "debris_components_removed", "debris_faces_removed", "components_united", "self_intersections_removed", "faces_reoriented"})
    result.fixes[key] = 0;

  // One timed step per stage of the repair (timings_s of the reports).
  std::optional<ScopedStep> step;
  step.emplace(progress, "repair.merge");
  TriMesh indexed = std::move(input);  // (taken by value: a caller that moves its mesh in saves a copy)
  result.fixes["vertices_merged"] = merge_close_vertices(indexed, config.merge_tolerance_m);
  const auto [repeated, duplicate] = remove_repeated_faces(indexed, config.remove_duplicate_faces);
  result.fixes["degenerate_faces_removed"] = repeated;
  result.fixes["duplicate_faces_removed"] = duplicate;

  step.emplace(progress, "repair.orient_and_stitch");
  const FaceKeys keys_before = face_keys(indexed);  // for the count of faces reoriented
  std::size_t split = 0;
  orient_consistently(indexed);  // when it cannot, the polygon-soup path of to_surface_mesh does
  release_free_memory();         // the merge's and orientation's tables, before the Surface_mesh
  SurfaceMesh mesh = internal::to_surface_mesh(std::move(indexed), &split);
  result.fixes["non_manifold_vertices_split"] += static_cast<std::int64_t>(split);

  if (config.stitch_borders && !CGAL::is_closed(mesh)) {
    result.fixes["borders_stitched"] = static_cast<std::int64_t>(PMP::stitch_borders(mesh));
    mesh.collect_garbage();
  }
  {
    // Zero-area faces (collinear corners) and the needles and caps CGAL collapses.
    const auto before = mesh.number_of_faces();
    PMP::remove_degenerate_faces(mesh);
    mesh.collect_garbage();
    result.fixes["degenerate_faces_removed"] += static_cast<std::int64_t>(before) - static_cast<std::int64_t>(mesh.number_of_faces());
  }
  step.emplace(progress, "repair.components");
  std::size_t components_left = 1;  // edge-connected components after this step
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
      components_left = components - removed;
    }
    mesh.collect_garbage();
    result.fixes["components_removed"] = static_cast<std::int64_t>(removed);
  }
  result.fixes["non_manifold_vertices_split"] += static_cast<std::int64_t>(PMP::duplicate_non_manifold_vertices(mesh));

  step.emplace(progress, "repair.holes");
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

  step.emplace(progress, "repair.debris");
  // Filling holes joins no components, so one component left has no debris beside it.
  if (config.remove_debris && components_left > 1) {
    const auto [components, faces] = remove_debris(mesh);
    result.fixes["debris_components_removed"] = components;
    result.fixes["debris_faces_removed"] = faces;
  }

  step.emplace(progress, "repair.self_intersections");
  // From here on the mesh is a TriMesh and the Surface_mesh is freed (on a million faces it is
  // most of the repair's memory); one is built again only when overlaps must be removed.
  bool closed = CGAL::is_closed(mesh);
  result.holes_left_open = closed ? 0 : static_cast<std::int64_t>(border_cycles(mesh).size());
  result.mesh = internal::to_tri_mesh(mesh);
  mesh = SurfaceMesh();
  std::int64_t before = internal::count_self_intersections(result.mesh);
  result.self_intersections_left = before;
  const bool unite = before > 0 && config.unite_overlapping_components && closed;
  const bool remove = before > 0 && config.remove_self_intersections;
  if (unite || remove) {
    SurfaceMesh work = internal::to_surface_mesh(result.mesh);
    if (unite) {
      result.fixes["components_united"] = unite_overlapping_components(work, progress);
      if (result.fixes["components_united"] > 0) before = result.self_intersections_left = internal::count_self_intersections(work);
    }
    if (remove && before > 0) {
      PMP::experimental::remove_self_intersections(work);
      work.collect_garbage();
      result.self_intersections_left = internal::count_self_intersections(work);
      result.fixes["self_intersections_removed"] = before - result.self_intersections_left;
    }
    closed = CGAL::is_closed(work);
    result.holes_left_open = closed ? 0 : static_cast<std::int64_t>(border_cycles(work).size());
    result.mesh = internal::to_tri_mesh(work);
  }

  step.emplace(progress, "repair.outward");
  // Each closed component bounds its volume from outside (nested shells as cavities). One
  // component (what the steps above leave in the common case) needs only its volume's sign;
  // several go through CGAL, which finds which shell lies inside which.
  if (closed) {
    if (components_left == 1 && !unite && !remove) {
      if (signed_volume(result.mesh) < 0) result.mesh.F.col(1).swap(result.mesh.F.col(2));
    } else {
      SurfaceMesh work = internal::to_surface_mesh(result.mesh);
      PMP::orient_to_bound_a_volume(work);
      result.mesh = internal::to_tri_mesh(work);
    }
  }
  result.fixes["faces_reoriented"] = count_flipped_faces(keys_before, result.mesh);
  return result;
}

TriMesh boolean(const TriMesh& a, const TriMesh& b, BooleanOp op, const std::string& what) {
  // Corefinement's box intersection draws pivots from CGAL's default generator: the order of
  // the new vertices (not the surface) depended on what ran before.
  internal::seed_cgal_random();
  SurfaceMesh sa = internal::to_surface_mesh(a), sb = internal::to_surface_mesh(b);
  for (const auto& [m, name] : {std::pair<const SurfaceMesh*, const char*>{&sa, "first"}, {&sb, "second"}}) {
    if (!CGAL::is_closed(*m) || !PMP::does_bound_a_volume(*m))
      throw ProcessError(what + ": the " + std::string(name) + " solid is not closed or does not bound a volume");
    if (internal::count_self_intersections(*m) > 0) throw ProcessError(what + ": the " + std::string(name) + " solid intersects itself");
  }
  SurfaceMesh out;
  bool ok = false;
  try {
    switch (op) {
      case BooleanOp::union_: ok = PMP::corefine_and_compute_union(sa, sb, out); break;
      case BooleanOp::difference: ok = PMP::corefine_and_compute_difference(sa, sb, out); break;
      case BooleanOp::intersection: ok = PMP::corefine_and_compute_intersection(sa, sb, out); break;
    }
  } catch (const std::exception& e) {
    throw ProcessError(what + ": corefinement failed: " + e.what());
  }
  if (!ok) throw ProcessError(what + ": the result would not be a manifold surface (the solids touch along an edge or at a vertex)");
  return internal::to_tri_mesh(out);
}

}  // namespace arthro::mesh
