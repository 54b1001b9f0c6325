#pragma once
// Signed distance to a closed triangle mesh, answered from a persistent search tree: built once,
// then queried as often as a solver needs (the equilibrium joint model samples it for every
// distance field it builds). CGAL stays in the .cpp file.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh {

/// Distance [m] from a point to the surface of a closed, outward-oriented mesh: negative
/// inside. The sign is that of (p - c) . n, with c the closest surface point and n the
/// angle-weighted pseudo-normal of the feature c lies on (face, edge or vertex; Baerentzen &
/// Aanaes 2005), which is exact for a closed 2-manifold in exact arithmetic. Where a sliver (a
/// face whose height is below 1e-3 of its longest edge, as corefinement leaves) takes part in
/// that feature, its normal can be turned round by a fold at the scale of rounding, and the sign
/// is taken from the parity of three rays instead (majority). The value does not depend on how
/// the mesh's vertices and faces are numbered. Queries are const and
/// safe to make from several threads.
class SignedDistance {
 public:
  /// InputError when the mesh has no faces or a face's vertex index is out of range.
  explicit SignedDistance(const TriMesh& mesh);
  ~SignedDistance();
  SignedDistance(const SignedDistance&) = delete;
  SignedDistance& operator=(const SignedDistance&) = delete;

  /// The surface point nearest p [m] and the face it lies on (its row of the mesh's F).
  struct Nearest {
    Eigen::Vector3d point;
    Eigen::Index face;
  };

  double operator()(const Eigen::Vector3d& p) const;
  /// The same, and in `nearest` the surface point the distance is to (one search for both).
  double operator()(const Eigen::Vector3d& p, Nearest& nearest) const;
  /// One value per row of `points` (#P by 3 [m]), computed on all cores.
  std::vector<double> values(const Eigen::MatrixX3d& points) const;
  /// The same values for a compact cluster of points (a brick of a distance field's grid): one
  /// tree query for the cluster's centre bounds every point's distance, and the faces within
  /// those bounds are searched directly. Equal to operator() up to rounding (the nearest point
  /// is constructed by other arithmetic than the tree's). Single-threaded.
  std::vector<double> values_near(const Eigen::MatrixX3d& points) const;
  /// The surface point nearest p, without the sign's work.
  Nearest nearest(const Eigen::Vector3d& p) const;
  /// The mesh's axis-aligned bounds [m].
  Eigen::Vector3d lower() const;
  Eigen::Vector3d upper() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace arthro::mesh
