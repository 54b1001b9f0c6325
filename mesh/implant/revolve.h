#pragma once
// Closed solids swept from a planar profile: the building block of the implant families.
#include <Eigen/Core>
#include <vector>

#include "common/tri_mesh.h"

namespace arthro::mesh::implant {

/// Sweeps the closed, simple polygon `loop` (#L points (a, r): axial position a and radius r > 0
/// from the axis) about the x axis over the angles [phi0, phi1] (phi1 - phi0 < 2 pi), sampled at
/// `segments` + 1 angles, and closes both ends with the planar cross-sections. A point (a, r) at
/// angle phi lands at (a, -r cos phi, r sin phi). `cap_pairs` triangulates the end caps: the loop
/// is two chains of equal length n (points 0..n-1 and 2n-1..n, matched pairwise), so each cap is
/// a strip of quads between them. Outward oriented.
TriMesh sweep_strip(const std::vector<Eigen::Vector2d>& loop, double phi0, double phi1, int segments);

/// Revolves the open profile `profile` (#P points (rho, z), rho ≥ 0; the first and last points
/// on the axis, rho = 0) a full turn about the z axis with `segments` angles. Points on the axis
/// become single vertices (poles). Outward oriented.
TriMesh revolve_about_z(const std::vector<Eigen::Vector2d>& profile, int segments);

/// Reverses every face when the signed volume is negative.
void orient_outward(TriMesh& mesh);

}  // namespace arthro::mesh::implant
