#pragma once
// Drawing points uniformly by area on a triangle mesh (scan simulation, distance sampling).
#include <algorithm>
#include <vector>

#include "common/random.h"
#include "common/tri_mesh.h"

namespace arthro::mesh::internal {

class AreaSampler {
 public:
  explicit AreaSampler(const TriMesh& mesh) : mesh_(mesh), cumulative_(static_cast<std::size_t>(mesh.num_faces())) {
    for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
      const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
      total_ += 0.5 * (b - a).cross(c - a).norm();
      cumulative_[static_cast<std::size_t>(f)] = total_;
    }
  }
  double area() const { return total_; }

  /// One point, and the unit normal of the face it lies on, from three draws of `rng`.
  void sample(Rng& rng, Eigen::Vector3d& point, Eigen::Vector3d& normal) const {
    const double r = rng.uniform() * total_;
    const auto f = static_cast<Eigen::Index>(std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), r) - cumulative_.begin()), cumulative_.size() - 1));
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) { u = 1 - u; v = 1 - v; }
    const Eigen::Vector3d a = mesh_.V.row(mesh_.F(f, 0)), b = mesh_.V.row(mesh_.F(f, 1)), c = mesh_.V.row(mesh_.F(f, 2));
    point = a + u * (b - a) + v * (c - a);
    normal = (b - a).cross(c - a).normalized();
  }

 private:
  const TriMesh& mesh_;
  std::vector<double> cumulative_;
  double total_ = 0;
};

}  // namespace arthro::mesh::internal
