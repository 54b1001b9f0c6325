#include "sim/mass_properties.h"

#include <cmath>
#include <sstream>

#include "common/error.h"
#include "mesh/topology.h"

namespace arthro::sim {

MassProperties mass_properties(const TriMesh& mesh, double density, const std::string& what) {
  if (!(density > 0.0) || !std::isfinite(density)) {
    std::ostringstream msg;
    msg << what << ": density_kg_per_m3 = " << density << " must be positive";
    throw InputError(msg.str());
  }
  if (mesh.empty()) throw InputError(what + ": the mesh has no faces, so it has no mass");
  const mesh::Topology topo = mesh::topology(mesh);
  if (!topo.closed_manifold()) {
    std::ostringstream msg;
    msg << what << ": mass properties need a closed, consistently oriented mesh, but it has " << topo.boundary_edges << " boundary edges, "
        << topo.non_manifold_edges << " non-manifold edges, " << topo.inconsistent_edges << " inconsistently oriented edges (run arthro repair)";
    throw InputError(msg.str());
  }

  // Covariance (second moments) of each tetrahedron (0, a, b, c) is det/120 * A C A^T with
  // A = [a b c] and C the canonical tetrahedron's [[2,1,1],[1,2,1],[1,1,2]]; sums are exact.
  // Vertices are taken relative to the mesh's first vertex to keep the sums well conditioned.
  const Eigen::Vector3d o = mesh.V.row(0).transpose();
  Eigen::Matrix3d canonical;
  canonical << 2, 1, 1, 1, 2, 1, 1, 1, 2;
  double six_volume = 0.0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    Eigen::Matrix3d A;
    for (int k = 0; k < 3; ++k) A.col(k) = mesh.V.row(mesh.F(f, k)).transpose() - o;
    const double det = A.determinant();
    six_volume += det;
    first += det * (A.col(0) + A.col(1) + A.col(2)) / 24.0;
    second += det / 120.0 * (A * canonical * A.transpose());
  }
  const double volume = six_volume / 6.0;
  if (!(volume > 0.0)) {
    std::ostringstream msg;
    msg << what << ": the mesh encloses volume " << volume * 1e9 << " mm^3; it must be positive (faces oriented outward)";
    throw InputError(msg.str());
  }
  MassProperties mp;
  mp.volume_m3 = volume;
  mp.mass_kg = density * volume;
  const Eigen::Vector3d c = first / volume;
  mp.p_com = c + o;
  const Eigen::Matrix3d central = density * (second - volume * c * c.transpose());
  mp.I_com = central.trace() * Eigen::Matrix3d::Identity() - central;
  return mp;
}

}  // namespace arthro::sim
