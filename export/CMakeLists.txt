find_package(ZLIB REQUIRED)

# export/ adds no CGAL translation unit of its own: the geometry it needs (repair, thickness,
# self-intersections) comes from mesh/.
add_library(arthro_export
  batch.cpp
  overhang.cpp
  print_repair.cpp
  printability.cpp
  process_profile.cpp
  write_part.cpp
)
target_link_libraries(arthro_export PUBLIC arthro_mesh arthro_common PRIVATE ZLIB::ZLIB)
