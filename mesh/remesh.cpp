#include "mesh/remesh.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>

#include "common/error.h"
#include "mesh/internal/cgal_mesh.h"

namespace arthro::mesh {

TriMesh remesh(const TriMesh& input, const RemeshConfig& config, Progress& progress) {
  if (config.edge_length_m < 0) throw InputError("remesh.edge_length_mm must be >= 0, got " + std::to_string(config.edge_length_m * 1e3));
  if (config.edge_length_m == 0) return input;
  auto step = progress.step("remesh");
  internal::SurfaceMesh mesh = internal::to_surface_mesh(input);
  CGAL::Polygon_mesh_processing::isotropic_remeshing(faces(mesh), config.edge_length_m, mesh,
                                                     CGAL::parameters::number_of_iterations(static_cast<unsigned>(config.iterations)));
  mesh.collect_garbage();
  return internal::to_tri_mesh(mesh);
}

}  // namespace arthro::mesh
