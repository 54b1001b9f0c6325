#include "mesh/decimate.h"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/GarlandHeckbert_plane_policies.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <utility>

#include "common/error.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/topology.h"

namespace arthro::mesh {

namespace SMS = CGAL::Surface_mesh_simplification;
using internal::Kernel;
using internal::Point;
using internal::SurfaceMesh;

namespace {

using Primitive = CGAL::AABB_face_graph_triangle_primitive<SurfaceMesh>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

// Tests points against the region: spheres and boxes directly, the near-mesh by an AABB tree.
class RegionTest {
 public:
  explicit RegionTest(const RegionOfInterest& roi) : roi_(roi) {
    if (roi.near_mesh) {
      near_ = internal::to_surface_mesh(*roi.near_mesh);
      tree_.emplace(faces(near_).first, faces(near_).second, near_);
      tree_->accelerate_distance_queries();
    }
  }
  bool contains(const Point& p) const {
    const Eigen::Vector3d q(p.x(), p.y(), p.z());
    for (const auto& s : roi_.spheres)
      if ((q - s.centre_m).squaredNorm() <= s.radius_m * s.radius_m) return true;
    for (const auto& b : roi_.boxes)
      if ((q.array() >= b.min_m.array()).all() && (q.array() <= b.max_m.array()).all()) return true;
    if (tree_) return tree_->squared_distance(p) <= roi_.near_distance_m * roi_.near_distance_m;
    return false;
  }

 private:
  const RegionOfInterest& roi_;
  SurfaceMesh near_;
  std::optional<Tree> tree_;
};

using GhPolicies = SMS::GarlandHeckbert_plane_policies<SurfaceMesh, Kernel>;

// A collapse cost, multiplied inside the region of interest.
template <class Base>
class WeightedCost : public Base {
 public:
  template <class... Args>
  WeightedCost(const RegionTest& region, double weight, Args&&... args) : Base(std::forward<Args>(args)...), region_(&region), weight_(weight) {}

  using Base::operator();  // Garland-Heckbert's policies are its placement too

  template <typename Profile>
  boost::optional<typename Profile::FT> operator()(const Profile& profile, const boost::optional<typename Profile::Point>& placement) const {
    auto cost = Base::operator()(profile, placement);
    if (cost && weight_ != 1.0 && (region_->contains(profile.p0()) || region_->contains(profile.p1())))
      *cost *= weight_;
    return cost;
  }

 private:
  const RegionTest* region_;
  double weight_;
};

// Stops at the face target or before the first collapse costlier than the error bound.
class StopPredicate {
 public:
  StopPredicate(std::size_t edge_target, double max_cost) : edge_target_(edge_target), max_cost_(max_cost) {}
  template <typename F, typename Profile>
  bool operator()(const F& current_cost, const Profile&, std::size_t, std::size_t current_edges) const {
    if (current_edges <= edge_target_) return true;
    return max_cost_ > 0 && current_cost > max_cost_;
  }

 private:
  std::size_t edge_target_;
  double max_cost_;
};

int faces_in_region(const TriMesh& mesh, const std::vector<bool>& inside) {
  int n = 0;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f)
    if (inside[static_cast<std::size_t>(mesh.F(f, 0))] || inside[static_cast<std::size_t>(mesh.F(f, 1))] || inside[static_cast<std::size_t>(mesh.F(f, 2))]) ++n;
  return n;
}

}  // namespace

std::vector<bool> in_region(const Eigen::MatrixX3d& points, const RegionOfInterest& roi) {
  RegionTest test(roi);
  std::vector<bool> inside(static_cast<std::size_t>(points.rows()));
  for (Eigen::Index i = 0; i < points.rows(); ++i) inside[static_cast<std::size_t>(i)] = test.contains(Point(points(i, 0), points(i, 1), points(i, 2)));
  return inside;
}

DecimateResult decimate(const TriMesh& input, const DecimateConfig& config, Progress& progress) {
  if (config.target_faces < 0 || config.max_error_m < 0)
    throw InputError("decimate: target_faces and max_error_mm must be >= 0, got " + std::to_string(config.target_faces) + " and " +
                     std::to_string(config.max_error_m * 1e3));
  if (config.roi_weight < 1.0) throw InputError("decimate.roi_weight must be >= 1, got " + std::to_string(config.roi_weight));
  if (config.max_error_m > 0 && config.cost != DecimateCost::garland_heckbert)
    throw InputError("decimate.max_error_mm = " + std::to_string(config.max_error_m * 1e3) +
                     " needs decimate.cost: garland_heckbert (its cost is a distance; lindstrom_turk's is not)");
  if (config.roi.near_mesh && !(config.roi.near_distance_m > 0))
    throw InputError("decimate: a region near another mesh needs a positive distance, got " + std::to_string(config.roi.near_distance_m * 1e3) + " mm");
  const Topology topo = topology(input);
  if (!topo.closed_manifold())
    throw InputError("decimate needs a closed 2-manifold (repair it first): " + std::to_string(topo.boundary_edges) + " boundary edges, " +
                     std::to_string(topo.non_manifold_edges) + " non-manifold edges, " + std::to_string(topo.non_manifold_vertices) + " non-manifold vertices");
  internal::seed_cgal_random();
  DecimateResult result;
  const bool weighted = !config.roi.empty() && config.roi_weight != 1.0;
  std::vector<bool> inside_before;
  if (!config.roi.empty()) {
    inside_before = in_region(input.V, config.roi);
    result.roi_faces_before = faces_in_region(input, inside_before);
  }
  const bool off = config.target_faces == 0 && config.max_error_m == 0;
  if (off || (config.target_faces > 0 && input.num_faces() <= config.target_faces && config.max_error_m == 0)) {
    result.mesh = input;
    result.roi_faces_after = result.roi_faces_before;
    return result;
  }

  auto step = progress.step("decimate");
  SurfaceMesh mesh = internal::to_surface_mesh(input);
  RegionTest region(config.roi);
  const double weight = weighted ? config.roi_weight : 1.0;
  // A closed triangle mesh has E = 3F/2.
  const std::size_t edge_target = config.target_faces > 0 ? static_cast<std::size_t>(config.target_faces) * 3 / 2 : 0;
  StopPredicate stop(edge_target, config.max_error_m * config.max_error_m);
  if (config.cost == DecimateCost::garland_heckbert) {
    WeightedCost<GhPolicies> policy(region, weight, mesh);
    SMS::Bounded_normal_change_placement<WeightedCost<GhPolicies>> placement(policy);
    SMS::edge_collapse(mesh, stop, CGAL::parameters::get_cost(policy).get_placement(placement));
  } else {
    const WeightedCost<SMS::LindstromTurk_cost<SurfaceMesh>> cost(region, weight);
    const SMS::Bounded_normal_change_placement<SMS::LindstromTurk_placement<SurfaceMesh>> placement;
    SMS::edge_collapse(mesh, stop, CGAL::parameters::get_cost(cost).get_placement(placement));
  }
  mesh.collect_garbage();
  result.mesh = internal::to_tri_mesh(mesh);
  if (!config.roi.empty()) result.roi_faces_after = faces_in_region(result.mesh, in_region(result.mesh.V, config.roi));
  return result;
}

}  // namespace arthro::mesh
