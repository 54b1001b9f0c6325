// The self-intersection proof of a triangle mesh: every pair of faces that meets other than by
// sharing a vertex or an edge, with exact (filtered) predicates, so "0" is a proof and not a
// sample. The broad phase is a uniform grid of our own over the faces' bounding boxes, walked on
// all cores; the narrow phase first tries floating-point plane tests whose margin makes a
// "separated" answer exact, and leaves the rest to CGAL's exact predicates and triangle and
// segment intersection tests. It counts the same pairs as CGAL's
// Polygon_mesh_processing::self_intersections (kept as the reference the tests compare with) at
// a fraction of its time and memory on large meshes.
#include <CGAL/Polygon_mesh_processing/self_intersections.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <vector>

#include "common/parallel.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/internal/self_intersections.h"

namespace arthro::mesh::internal {

namespace {

using Face = std::array<std::uint32_t, 3>;

// A face's bounding box in floats rounded outwards: half the memory of doubles, never smaller.
struct Box {
  std::array<float, 3> lo, hi;
};

bool boxes_overlap(const Box& a, const Box& b) {
  for (int k = 0; k < 3; ++k)
    if (a.hi[k] < b.lo[k] || b.hi[k] < a.lo[k]) return false;
  return true;
}

using V3 = Eigen::Vector3d;

V3 vec(const Point& p) { return {p.x(), p.y(), p.z()}; }

// Floating-point shortcuts that prove two faces apart. Each value below is a product of at most
// four differences of input coordinates (a difference of two doubles is exact to 2^-53 of
// itself), so its rounding error stays below 100 * 2^-53 ≈ 1.1e-14 of the product of their
// lengths. A side is trusted only when the value exceeds 1e-12 of that product: a "separated"
// answer is then exact, and anything closer goes to CGAL's exact predicates.
constexpr double kTrust = 1e-12;

// Whether every point of `pts` lies strictly on the positive side (`both_ways`: or every one
// strictly on the negative side) of the plane through o with normal `normal`, the squared
// lengths of whose factors multiply to `scale2` (compared squared: no square roots).
bool strictly_beyond(const V3& o, const V3& normal, double scale2, std::initializer_list<V3> pts, bool both_ways) {
  int sign = 0;
  for (const V3& x : pts) {
    const V3 d = x - o;
    const double v = normal.dot(d);
    if (v * v <= kTrust * kTrust * scale2 * d.squaredNorm()) return false;
    const int side = v > 0 ? 1 : -1;
    if ((sign != 0 && side != sign) || (!both_ways && side < 0)) return false;
    sign = side;
  }
  return true;
}

// A face (t0, t1, t2) as its corners, its normal (t1 - t0) x (t2 - t0) and that normal's
// squared scale.
struct Tri {
  V3 t[3];
  V3 n;
  double scale2;
  Tri(const V3& a, const V3& b, const V3& c) : t{a, b, c}, n((b - a).cross(c - a)), scale2((b - a).squaredNorm() * (c - a).squaredNorm()) {}
  // The plane through edge k (corner k to corner k + 1) perpendicular to the face, with the
  // outward normal edge x n.
  bool edge_plane_separates(int k, std::initializer_list<V3> pts) const {
    const V3 e = t[(k + 1) % 3] - t[k];
    return strictly_beyond(t[k], e.cross(n), e.squaredNorm() * scale2, pts, false);
  }
  bool face_plane_separates(std::initializer_list<V3> pts) const { return strictly_beyond(t[0], n, scale2, pts, true); }
};

// Corners and faces as the count reads them: from arrays of its own, or from a TriMesh in place
// (no copy of a million-face mesh).
struct ArrayGeometry {
  std::vector<Point> points;
  std::vector<Face> faces;
  std::size_t num_faces() const { return faces.size(); }
  const Point& point(std::uint32_t v) const { return points[v]; }
  const Face& face(std::size_t f) const { return faces[f]; }
};
struct TriMeshGeometry {
  const TriMesh& mesh;
  std::size_t num_faces() const { return static_cast<std::size_t>(mesh.num_faces()); }
  Point point(std::uint32_t v) const {
    const auto i = static_cast<Eigen::Index>(v);
    return Point(mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
  }
  Face face(std::size_t f) const {
    const auto i = static_cast<Eigen::Index>(f);
    return {static_cast<std::uint32_t>(mesh.F(i, 0)), static_cast<std::uint32_t>(mesh.F(i, 1)), static_cast<std::uint32_t>(mesh.F(i, 2))};
  }
};

// Whether faces a and b meet other than in the corners or the edge they share.
template <class Geometry>
bool faces_intersect(const Geometry& g, const Face& a, const Face& b) {
  const auto p = [&](std::uint32_t v) { return g.point(v); };
  int shared = 0, ia = -1, ib = -1;  // ia, ib: a corner of a and of b that is shared
  int ja = -1, jb = -1;              // the second shared pair, if any
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) {
        if (shared == 0) ia = i, ib = j;
        else ja = i, jb = j;
        ++shared;
      }
  if (shared == 3) return true;  // the same three corners: the faces coincide
  if (shared == 2) {
    // One edge in common: they overlap only if they fold onto each other, i.e. their opposite
    // corners are coplanar with the edge and on the same side of it. Both normals relative to
    // the edge pointing clearly apart rules that out (coplanar or not).
    const Point e0 = p(a[ia]);
    const Point e1 = p(a[ja]);
    const Point oa = p(a[3 - ia - ja]);
    const Point ob = p(b[3 - ib - jb]);
    const V3 e = vec(e1) - vec(e0), da = vec(oa) - vec(e0), db = vec(ob) - vec(e0);
    const double fold = e.cross(da).dot(e.cross(db));
    if (fold < 0 && fold * fold > kTrust * kTrust * e.squaredNorm() * e.squaredNorm() * da.squaredNorm() * db.squaredNorm()) return false;
    return CGAL::coplanar(e0, e1, oa, ob) && CGAL::coplanar_orientation(e0, e1, oa, ob) == CGAL::POSITIVE;
  }
  if (shared == 1) {
    // One corner s in common. Rotate both faces to start at s: a = (s, a1, a2), b = (s, b1, b2).
    const Point s = p(a[ia]);
    const Point a1 = p(a[(ia + 1) % 3]);
    const Point a2 = p(a[(ia + 2) % 3]);
    const Point b1 = p(b[(ib + 1) % 3]);
    const Point b2 = p(b[(ib + 2) % 3]);
    // Apart if b's other corners lie strictly beyond a plane through s that a lies on or behind
    // (every point of b but s is then beyond it): a's plane, or the planes through a's two edges
    // at s perpendicular to a; likewise the other way round.
    const Tri ta(vec(s), vec(a1), vec(a2)), tb(vec(s), vec(b1), vec(b2));
    if (ta.face_plane_separates({tb.t[1], tb.t[2]}) || tb.face_plane_separates({ta.t[1], ta.t[2]}) || ta.edge_plane_separates(0, {tb.t[1], tb.t[2]}) ||
        ta.edge_plane_separates(2, {tb.t[1], tb.t[2]}) || tb.edge_plane_separates(0, {ta.t[1], ta.t[2]}) || tb.edge_plane_separates(2, {ta.t[1], ta.t[2]}))
      return false;
    // Otherwise, exactly: they meet beyond s when the edge opposite s in one crosses the other.
    const Kernel::Triangle_3 ka(s, a1, a2), kb(s, b1, b2);
    return CGAL::do_intersect(ka, Kernel::Segment_3(b1, b2)) || CGAL::do_intersect(kb, Kernel::Segment_3(a1, a2));
  }
  // No corner in common: apart if a face plane or a plane through an edge perpendicular to its
  // face has the other face strictly beyond it (for coplanar faces one of the six edges does).
  const Tri ta(vec(p(a[0])), vec(p(a[1])), vec(p(a[2]))), tb(vec(p(b[0])), vec(p(b[1])), vec(p(b[2])));
  const std::initializer_list<V3> pa{ta.t[0], ta.t[1], ta.t[2]}, pb{tb.t[0], tb.t[1], tb.t[2]};
  if (ta.face_plane_separates(pb) || tb.face_plane_separates(pa)) return false;
  for (int k = 0; k < 3; ++k)
    if (ta.edge_plane_separates(k, pb) || tb.edge_plane_separates(k, pa)) return false;
  const Kernel::Triangle_3 ka(p(a[0]), p(a[1]), p(a[2])), kb(p(b[0]), p(b[1]), p(b[2]));
  return CGAL::do_intersect(ka, kb);
}

// Counts the intersecting pairs among faces whose corners are `points`. Degenerate faces
// (collinear corners) count once each and take no further part, as in CGAL.
template <class Geometry>
std::int64_t count_pairs(const Geometry& g) {
  const std::size_t n = g.num_faces();
  if (n == 0) return 0;
  std::vector<Box> box(n);
  std::vector<char> degenerate(n, 0);
  double extent_sum = 0;
  std::array<double, 3> lo{}, hi{};
  lo.fill(std::numeric_limits<double>::infinity());
  hi.fill(-std::numeric_limits<double>::infinity());
  std::size_t live = 0;
  for (std::size_t f = 0; f < n; ++f) {
    const Face face = g.face(f);
    const Point a = g.point(face[0]), b = g.point(face[1]), c = g.point(face[2]);
    for (int k = 0; k < 3; ++k) {
      box[f].lo[k] = std::nextafter(static_cast<float>(std::min({a[k], b[k], c[k]})), -std::numeric_limits<float>::infinity());
      box[f].hi[k] = std::nextafter(static_cast<float>(std::max({a[k], b[k], c[k]})), std::numeric_limits<float>::infinity());
    }
    if (CGAL::collinear(a, b, c)) {
      degenerate[f] = 1;
      continue;
    }
    ++live;
    double extent = 0;
    for (int k = 0; k < 3; ++k) {
      extent = std::max(extent, static_cast<double>(box[f].hi[k] - box[f].lo[k]));
      lo[k] = std::min(lo[k], static_cast<double>(box[f].lo[k]));
      hi[k] = std::max(hi[k], static_cast<double>(box[f].hi[k]));
    }
    extent_sum += extent;
  }
  std::int64_t count = static_cast<std::int64_t>(n - live);
  if (live < 2) return count;

  // Cells about one and a half mean faces wide (each face then lies in a few cells and a cell
  // holds a few dozen), made coarser if the grid would need more than 2^31 cells.
  const double span = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  double cell = std::max(1.5 * extent_sum / static_cast<double>(live), span / 1024.0);
  if (!(cell > 0)) cell = 1.0;  // every face in one point: only degenerate ones, handled above
  std::array<std::int64_t, 3> dims{};
  for (;;) {
    for (int k = 0; k < 3; ++k) dims[k] = static_cast<std::int64_t>(std::floor((hi[k] - lo[k]) / cell)) + 1;
    if (static_cast<double>(dims[0]) * static_cast<double>(dims[1]) * static_cast<double>(dims[2]) < 2147483648.0) break;
    cell *= 2;
  }
  const auto cell_of = [&](double x, int k) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((x - lo[k]) / cell)), 0, dims[k] - 1);
  };
  const auto key_of = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return static_cast<std::uint64_t>(i + dims[0] * (j + dims[1] * k));
  };

  // One entry (cell << 32 | face) per cell a face's box touches. Faces whose box spans more than
  // 512 cells are "large": they are kept out of the grid and compared with the grid's faces cell
  // by cell, and with one another directly.
  std::vector<std::uint64_t> entries;
  entries.reserve(4 * live);
  std::vector<std::uint32_t> large;
  std::vector<std::array<std::int64_t, 6>> large_cells;  // their cell ranges
  std::vector<std::array<std::int32_t, 3>> low(n);          // each face's lowest cell
  for (std::size_t f = 0; f < n; ++f) {
    if (degenerate[f]) continue;
    std::array<std::int64_t, 3> c0{}, c1{};
    for (int k = 0; k < 3; ++k) c0[k] = cell_of(box[f].lo[k], k), c1[k] = cell_of(box[f].hi[k], k);
    low[f] = {static_cast<std::int32_t>(c0[0]), static_cast<std::int32_t>(c0[1]), static_cast<std::int32_t>(c0[2])};
    if ((c1[0] - c0[0] + 1) * (c1[1] - c0[1] + 1) * (c1[2] - c0[2] + 1) > 512) {
      large.push_back(static_cast<std::uint32_t>(f));
      large_cells.push_back({c0[0], c0[1], c0[2], c1[0], c1[1], c1[2]});
      continue;
    }
    for (std::int64_t k = c0[2]; k <= c1[2]; ++k)
      for (std::int64_t j = c0[1]; j <= c1[1]; ++j)
        for (std::int64_t i = c0[0]; i <= c1[0]; ++i) entries.push_back(key_of(i, j, k) << 32 | f);
  }
  std::sort(entries.begin(), entries.end());

  // Runs of entries of one cell. A pair is counted only in the cell holding the lowest corner of
  // its boxes' overlap: once, however many cells both touch.
  std::vector<std::size_t> run_start;
  std::vector<std::uint64_t> run_key;
  for (std::size_t e = 0; e < entries.size(); ++e)
    if (e == 0 || entries[e] >> 32 != entries[e - 1] >> 32) run_start.push_back(e), run_key.push_back(entries[e] >> 32);
  run_start.push_back(entries.size());
  // (The cell of the overlap's lowest corner is the larger of the two faces' lowest cells per
  // axis: cell_of does not decrease.)
  const auto counted_here = [&](std::uint32_t a, std::uint32_t b, std::uint64_t key) {
    return key_of(std::max(low[a][0], low[b][0]), std::max(low[a][1], low[b][1]), std::max(low[a][2], low[b][2])) == key;
  };
  std::atomic<std::int64_t> found{0};
  parallel_for(run_key.size(), [&](std::size_t begin, std::size_t end) {
    std::int64_t local = 0;
    for (std::size_t r = begin; r < end; ++r)
      for (std::size_t x = run_start[r]; x < run_start[r + 1]; ++x) {
        const auto fa = static_cast<std::uint32_t>(entries[x]);
        for (std::size_t y = x + 1; y < run_start[r + 1]; ++y) {
          const auto fb = static_cast<std::uint32_t>(entries[y]);
          if (boxes_overlap(box[fa], box[fb]) && counted_here(fa, fb, run_key[r])) local += faces_intersect(g, g.face(fa), g.face(fb));
        }
      }
    found += local;
  });
  // Each large face against the grid's faces in the cells its box covers, then against the later
  // large faces. The covered cells are found row by row (a row of cells along x has consecutive
  // keys: one search, then a walk), or all occupied cells are scanned when that is fewer.
  // (Handed out 64 faces at a time: a few thousand large faces are too few for parallel_for.)
  parallel_tasks((large.size() + 63) / 64, [&](std::size_t task) {
    std::int64_t local = 0;
    for (std::size_t l = 64 * task; l < std::min(large.size(), 64 * task + 64); ++l) {
      const std::uint32_t fa = large[l];
      const auto& c = large_cells[l];
      const auto visit = [&](std::size_t r) {
        for (std::size_t x = run_start[r]; x < run_start[r + 1]; ++x) {
          const auto fb = static_cast<std::uint32_t>(entries[x]);
          if (boxes_overlap(box[fa], box[fb]) && counted_here(fa, fb, run_key[r])) local += faces_intersect(g, g.face(fa), g.face(fb));
        }
      };
      const double rows = static_cast<double>(c[4] - c[1] + 1) * static_cast<double>(c[5] - c[2] + 1);
      if (rows < static_cast<double>(run_key.size())) {
        for (std::int64_t k = c[2]; k <= c[5]; ++k)
          for (std::int64_t j = c[1]; j <= c[4]; ++j) {
            const std::uint64_t last = key_of(c[3], j, k);
            for (auto it = std::lower_bound(run_key.begin(), run_key.end(), key_of(c[0], j, k)); it != run_key.end() && *it <= last; ++it)
              visit(static_cast<std::size_t>(it - run_key.begin()));
          }
      } else {
        for (std::size_t r = 0; r < run_key.size(); ++r) {
          const auto key = static_cast<std::int64_t>(run_key[r]);
          const std::int64_t i = key % dims[0], j = key / dims[0] % dims[1], k = key / (dims[0] * dims[1]);
          if (i >= c[0] && i <= c[3] && j >= c[1] && j <= c[4] && k >= c[2] && k <= c[5]) visit(r);
        }
      }
      for (std::size_t m = l + 1; m < large.size(); ++m)
        if (boxes_overlap(box[fa], box[large[m]])) local += faces_intersect(g, g.face(fa), g.face(large[m]));
    }
    found += local;
  });
  return count + found.load();
}

}  // namespace

std::int64_t count_self_intersections(const SurfaceMesh& mesh) {
  ArrayGeometry g;
  g.points.resize(mesh.num_vertices());
  for (auto v : mesh.vertices()) g.points[v.idx()] = mesh.point(v);
  g.faces.reserve(mesh.number_of_faces());
  for (auto f : mesh.faces()) {
    Face face{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      if (k < 3) face[static_cast<std::size_t>(k++)] = static_cast<std::uint32_t>(v.idx());
    g.faces.push_back(face);
  }
  return count_pairs(g);
}

std::int64_t count_self_intersections(const TriMesh& mesh) { return count_pairs(TriMeshGeometry{mesh}); }

std::int64_t count_self_intersections_cgal(const TriMesh& mesh) {
  const SurfaceMesh sm = to_surface_mesh(mesh);
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections<CGAL::Parallel_if_available_tag>(sm, std::back_inserter(pairs));
  return static_cast<std::int64_t>(pairs.size());
}

}  // namespace arthro::mesh::internal
