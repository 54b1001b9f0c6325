#pragma once
// Mass, centre of mass and inertia of a closed triangle mesh of uniform density.
#include <Eigen/Core>
#include <string>

#include "common/tri_mesh.h"

namespace arthro::sim {

struct MassProperties {
  double volume_m3 = 0.0;
  double mass_kg = 0.0;
  Eigen::Vector3d p_com = Eigen::Vector3d::Zero();     ///< centre of mass, mesh frame [m]
  Eigen::Matrix3d I_com = Eigen::Matrix3d::Zero();     ///< inertia about the COM, mesh axes [kg m^2]
};

/// Exact for the polyhedron (divergence theorem over signed tetrahedra from the origin).
/// Throws InputError when the mesh is not a closed, consistently oriented 2-manifold or
/// encloses no volume, or the density is not positive and finite. An inward-oriented mesh is
/// an error too: `what` names it (e.g. the body), for the message.
MassProperties mass_properties(const TriMesh& mesh, double density_kg_per_m3, const std::string& what = "mesh");

}  // namespace arthro::sim
