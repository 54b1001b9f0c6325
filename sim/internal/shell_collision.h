#pragma once
// Contacts of a body's sphere shell with a fixed triangle mesh, for the spheres within reach of
// the mesh only. Bullet's compound algorithm tests every sphere of a shell against the mesh's tree
// every step, and its sphere-mesh algorithm makes and frees a sphere-triangle algorithm for every
// face it meets; a shell on a joint has a few of its hundreds of spheres touching. Here each
// sphere's exact distance to the mesh, with how far it has moved relative to the mesh since,
// bounds its distance now (a distance is 1-Lipschitz), so a sphere is looked at only once it may
// have come within its radius plus Bullet's contact threshold, and measured again only when it
// has moved that far. A sphere within reach gets, from each face within reach, the point Bullet's
// sphere-triangle detector makes: the face's point nearest the centre, the normal from it to the
// centre, the depth its distance less the radius (the detector takes the last edge within reach
// where this takes the nearest point; they differ only where two edges are within reach). The
// points go into one Bullet manifold per sphere, refreshed as Bullet's compound refreshes its
// children's, and Bullet solves them as its own.
//
// The contacts are those of Bullet's walk, made in another order, so trajectories agree to the
// solver's rounding, amplified as a free body's motion amplifies it (tests compare the two:
// SolverSettings::cull_shell_spheres).
//
// Internal to sim/internal (Bullet's headers).
#include <btBulletCollisionCommon.h>

#include <memory>
#include <vector>

#include "mesh/signed_distance.h"

namespace arthro::sim::internal {

/// A moving body's sphere shell: each sphere's transform in the body's collision-object frame
/// (Bullet units) and the one sphere shape they share. Set as the user pointer of the body's
/// top-level shape.
struct ShellSpheres {
  std::vector<btTransform> X_OS;
  const btSphereShape* sphere = nullptr;
};

/// A fixed mesh's exact distances, in metres in its collision-object frame, and Bullet's length
/// units per metre. Set as the user pointer of its btBvhTriangleMeshShape.
struct MeshDistance {
  std::unique_ptr<mesh::SignedDistance> distance;
  double units_per_m = 1.0;
};

/// Registers the shell-against-mesh contact on `dispatcher` for both orders of a compound and a
/// triangle mesh; pairs whose shapes carry no ShellSpheres / MeshDistance go to `config`'s own
/// algorithm. Must outlive every collision algorithm the dispatcher makes.
class ShellMeshContact {
 public:
  ShellMeshContact(btCollisionDispatcher& dispatcher, btCollisionConfiguration& config);
  ~ShellMeshContact();
  ShellMeshContact(const ShellMeshContact&) = delete;
  ShellMeshContact& operator=(const ShellMeshContact&) = delete;

 private:
  struct CreateFunc;
  std::unique_ptr<CreateFunc> shell_first_, mesh_first_;
};

}  // namespace arthro::sim::internal
