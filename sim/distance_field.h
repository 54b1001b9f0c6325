#pragma once
// A bone's signed distance as a smooth field: a cubic B-spline over a regular grid in the
// bone's body frame whose nodes are the mesh's signed distances. The equilibrium model's contact
// energy is evaluated on it: twice continuously differentiable in the query point, so the
// energy is smooth in the bones' poses, and independent of the mesh's numbering.
#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "mesh/signed_distance.h"

namespace arthro::sim {

/// Nodes are computed lazily, a brick of 4 x 4 x 4 at a time, the first time a query needs
/// them, and kept: only the bricks near where bones actually meet are ever computed. A brick
/// whose centre is farther than `band_m` (plus its half diagonal) outside the surface is not
/// computed; its nodes hold that centre distance, which keeps the field above
/// band_m - 3.5 spacing there (the B-spline's stencil reaches 2 sqrt(3) spacing). A query
/// whose stencil reaches a far brick reads values no lower than band_m - 5.2 spacing (the
/// stencil's diameter): a band that much above the contact thickness keeps contact exact. Queries closer to the surface than that are exact B-spline values.
///
/// Accuracy: the B-spline approximates a smooth distance to O(spacing^2 x curvature): 8 um
/// for a 10 mm radius at 0.5 mm spacing.
///
/// Thread-safe: threads may query one field at once. A brick is a pure function of the
/// surface, the spacing and its place, so when two threads compute the same brick one copy is
/// kept and the other dropped, and every query returns the same value whichever thread, order
/// or earlier query filled the cache. A field can so be shared by the copies of a contact
/// (one per thread) and by every joint built from the same bone (the optimiser's evaluations).
class DistanceField {
 public:
  /// `surface` is the bone's closed surface in its body frame; InputError for a spacing or band
  /// that is not positive.
  DistanceField(std::shared_ptr<const mesh::SignedDistance> surface, double spacing_m, double band_m);

  struct Sample {
    double value = 0.0;                                         ///< [m], negative inside
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();         ///< d value / d p
    Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();          ///< second derivatives [1/m]
  };
  /// The field at p_B [m]. Outside the grid (beyond the mesh's bounds plus the band) and in
  /// bricks too far from the surface: {far value >= band_m, zero derivatives}.
  /// With `level`: where the value is at least `level` only the value is computed (a contact
  /// sample that does not touch needs no derivatives).
  Sample at(const Eigen::Vector3d& p_B, double level = std::numeric_limits<double>::infinity()) const;
  /// Whether the field at p_B is certainly above `level` (a query in a far brick or outside
  /// the grid); cheaper than at().
  bool far_above(const Eigen::Vector3d& p_B, double level) const { return lower_bound(p_B) > level; }
  /// A value the field at p_B is certainly not below, known without evaluating it: in a far
  /// brick or outside the grid; -infinity elsewhere.
  double lower_bound(const Eigen::Vector3d& p_B) const;
  /// The field's gradient is at most this long: each partial derivative of the B-spline is a
  /// weighted mean of node differences over one spacing, at most 1 for a distance.
  static constexpr double kLipschitz = 1.7320508075688772;

  double spacing_m() const { return spacing_; }
  double band_m() const { return band_; }
  /// Bricks whose nodes were computed and kept (far bricks not counted).
  int bricks_computed() const { return computed_.load(std::memory_order_relaxed); }

  ~DistanceField();
  DistanceField(const DistanceField&) = delete;
  DistanceField& operator=(const DistanceField&) = delete;

 private:
  static constexpr int kBrick = 4;
  struct Brick {
    bool far = false;
    double far_value = 0.0;
    std::vector<double> nodes;  // kBrick^3, x fastest
  };
  const Brick& brick(int bi, int bj, int bk) const;

  std::shared_ptr<const mesh::SignedDistance> surface_;
  double spacing_ = 0.0, band_ = 0.0;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i nodes_ = Eigen::Vector3i::Zero(), bricks_ = Eigen::Vector3i::Zero();
  // Per brick: null until a query needs it, then the brick, owned by the field (deleted in the
  // destructor); set once by compare-and-swap.
  mutable std::unique_ptr<std::atomic<const Brick*>[]> cache_;
  std::size_t cache_size_ = 0;
  mutable std::atomic<int> computed_{0};
};

}  // namespace arthro::sim
