find_package(CGAL 5.5 REQUIRED)
find_package(assimp REQUIRED)
find_package(ZLIB REQUIRED)
# TBB: CGAL's parallel self-intersection test, the reference the tests compare our own count
# with (internal/self_intersections.cpp), and only that.
find_package(TBB REQUIRED)

# The CGAL translation units are the slow ones to compile: one per algorithm family, and
# CGAL headers never leave this folder's .cpp files (mesh/internal/cgal_mesh.h is private).
add_library(arthro_mesh
  cleanup.cpp
  decimate.cpp
  mesh_io.cpp
  normals.cpp
  metrics.cpp
  signed_distance.cpp
  point_cloud_io.cpp
  reconstruct.cpp
  register.cpp
  remesh.cpp
  repair.cpp
  scan_sim.cpp
  scan_to_surface.cpp
  shapes.cpp
  smooth.cpp
  subdivide.cpp
  thickness.cpp
  topology.cpp
  implant/distal_humerus.cpp
  implant/family.cpp
  implant/install.cpp
  implant/radial_head.cpp
  implant/revolve.cpp
  internal/assimp_reader.cpp
  internal/cgal_mesh.cpp
  internal/knn.cpp
  internal/parse.cpp
  internal/self_intersections.cpp
  internal/ply_off.cpp
)
target_link_libraries(arthro_mesh
  PUBLIC arthro_common
  PRIVATE CGAL::CGAL assimp::assimp ZLIB::ZLIB TBB::tbb)
target_compile_definitions(arthro_mesh PRIVATE CGAL_EIGEN3_ENABLED)
set_source_files_properties(internal/self_intersections.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_LINKED_WITH_TBB)

if(ARTHRO_SANITIZE)
  # CGAL 5.5's Poisson_reconstruction_function::Cell_hint::get() binds a reference to a null
  # cell the first time it is used (s_iterator_to(*nullptr)): undefined behaviour to UBSan,
  # harmless in practice. Only that check is off, and only in the file that instantiates it.
  set_source_files_properties(reconstruct.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=null)
endif()
