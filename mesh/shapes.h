#pragma once
// Analytic shapes as triangle meshes [m]: the validation scenes' bodies and the tests' shapes.
// Closed and outward-oriented unless said otherwise.
#include "common/tri_mesh.h"

namespace arthro::mesh {

/// Icosphere: an icosahedron subdivided `levels` times and projected on the sphere.
TriMesh sphere(double radius_m, int levels);
/// Sphere scaled by (a, b, c) along x, y, z.
TriMesh ellipsoid(double a_m, double b_m, double c_m, int levels);
/// Torus around z: tube radius r, centre-line radius R, n x m quads split in two.
TriMesh torus(double R_m, double r_m, int n, int m);
/// Axis-aligned box from two corners, 12 triangles.
TriMesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

/// Closed cylinder around z from -half_length to +half_length: `segments` around, `rings`
/// vertex rings along the side, a centre vertex on each cap.
TriMesh cylinder(double radius_m, double half_length_m, int segments, int rings);
/// Open half-pipe around z (the half with y <= 0), faces towards the axis: a groove a cylinder
/// of a slightly smaller radius lies in.
TriMesh trough(double radius_m, double half_length_m, int segments, int rings);
/// Open lower half of an icosphere (the faces whose centroid has y <= 0), faces towards the
/// centre: a socket a slightly smaller sphere sits in.
TriMesh bowl(double radius_m, int levels);

}  // namespace arthro::mesh
