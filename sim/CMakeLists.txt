# Bullet is built in double precision on Debian as the *-float64 libraries; its headers and
# BT_USE_DOUBLE_PRECISION stay private to this folder (only sim/internal/ includes Bullet).
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)

add_library(arthro_sim
  analysis.cpp
  articular_contact.cpp
  cartilage.cpp
  contact_law.cpp
  distance_field.cpp
  equilibrium_scenes.cpp
  equilibrium.cpp
  joint.cpp
  joint_analysis.cpp
  ligament_law.cpp
  mass_properties.cpp
  model.cpp
  protocol.cpp
  validation.cpp
  wrap_geometry.cpp
  world.cpp
  internal/bullet_world.cpp
  internal/hacd.cpp
  internal/node_field_contact.cpp
  internal/shell_collision.cpp
)
target_link_libraries(arthro_sim PUBLIC arthro_mesh arthro_common)

# The Bullet translation units (tests/CMakeLists.txt compiles them again for ThreadSanitizer).
set(bullet_sources internal/bullet_world.cpp internal/hacd.cpp internal/node_field_contact.cpp internal/shell_collision.cpp)
set_source_files_properties(${bullet_sources} PROPERTIES COMPILE_DEFINITIONS BT_USE_DOUBLE_PRECISION)
list(TRANSFORM bullet_sources PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/ OUTPUT_VARIABLE ARTHRO_SIM_BULLET_SOURCES)
set(ARTHRO_SIM_BULLET_SOURCES ${ARTHRO_SIM_BULLET_SOURCES} PARENT_SCOPE)
target_include_directories(arthro_sim SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
target_link_directories(arthro_sim PRIVATE ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS})
target_link_libraries(arthro_sim PRIVATE HACD-float64 BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
