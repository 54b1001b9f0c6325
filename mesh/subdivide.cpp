#include "mesh/subdivide.h"

#include <CGAL/subdivision_method_3.h>

#include "common/error.h"
#include "mesh/internal/cgal_mesh.h"
#include "mesh/topology.h"

namespace arthro::mesh {

TriMesh subdivide_loop(const TriMesh& input, int levels) {
  if (levels < 0 || levels > 8) throw InputError("subdivision levels must be in [0, 8], got " + std::to_string(levels));
  if (!topology(input).closed_manifold()) throw InputError("Loop subdivision needs a closed 2-manifold; repair the mesh first");
  if (levels == 0) return input;
  internal::SurfaceMesh mesh = internal::to_surface_mesh(input);
  CGAL::Subdivision_method_3::Loop_subdivision(mesh, CGAL::parameters::number_of_iterations(static_cast<unsigned>(levels)));
  return internal::to_tri_mesh(mesh);
}

}  // namespace arthro::mesh
