configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/common/version.h @ONLY)

add_library(arthro_common
  atomic_file.cpp
  csv.cpp
  error.cpp
  file_name.cpp
  number_text.cpp
  parallel.cpp
  plot.cpp
  progress.cpp
  read_file.cpp
  sha256.cpp
  units.cpp
)
target_include_directories(arthro_common PUBLIC ${ARTHRO_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(arthro_common PUBLIC Eigen3::Eigen PRIVATE Threads::Threads)
