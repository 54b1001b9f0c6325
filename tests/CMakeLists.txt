find_package(GTest REQUIRED)
include(GoogleTest)

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(arthro_test_support STATIC support/run_cli.cpp support/synthetic_photo.cpp support/temp_dir.cpp)
target_link_libraries(arthro_test_support PUBLIC arthro_common GTest::gtest PRIVATE ${OpenCV_LIBS})
target_include_directories(arthro_test_support SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_include_directories(arthro_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(arthro_test_support PRIVATE ARTHRO_SOURCE_DIR="${ARTHRO_ROOT}")

# Each test executable links the one library it tests (and what that library links): a test of
# sim/ cannot reach pipeline/. Tests that read the sample through the spec readers are pipeline's.
function(arthro_test name)
  cmake_parse_arguments(PARSE_ARGV 1 T "" "" "LINK;SOURCES")
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE arthro_test_support ${T_LINK} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    ARTHRO_SOURCE_DIR="${ARTHRO_ROOT}"
    ARTHRO_BINARY="$<TARGET_FILE:arthro>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

arthro_test(common_tests LINK arthro_common SOURCES
  common/atomic_file_test.cpp
  common/csv_test.cpp
  common/file_name_test.cpp
  common/parallel_test.cpp
  common/plot_test.cpp
  common/public_headers_test.cpp
  common/random_test.cpp
  common/sha256_test.cpp
  common/units_test.cpp
  tools/fuzz_script_test.cpp)

arthro_test(mesh_io_tests LINK arthro_mesh SOURCES
  mesh/mesh_io_test.cpp
  mesh/point_cloud_io_test.cpp)

arthro_test(mesh_tests LINK arthro_mesh SOURCES
  mesh/cleanup_test.cpp
  mesh/decimate_test.cpp
  mesh/implant_test.cpp
  mesh/install_test.cpp
  mesh/metrics_test.cpp
  mesh/reconstruct_test.cpp
  mesh/register_test.cpp
  mesh/remesh_test.cpp
  mesh/repair_test.cpp
  mesh/scan_sim_test.cpp
  mesh/scan_to_surface_test.cpp
  mesh/smooth_test.cpp
  mesh/subdivide_test.cpp
  mesh/thickness_test.cpp
  mesh/topology_test.cpp)

arthro_test(export_tests LINK arthro_export SOURCES
  export/print_repair_test.cpp
  export/overhang_test.cpp
  export/printability_test.cpp
  export/slicer_validation_test.cpp
  export/write_part_test.cpp)

arthro_test(pipeline_tests LINK arthro_pipeline SOURCES
  pipeline/bad_input_test.cpp
  pipeline/cli_test.cpp
  pipeline/config_test.cpp
  pipeline/elbow_sample_test.cpp
  pipeline/export_cli_test.cpp
  pipeline/implant_objective_sample_test.cpp
  pipeline/joint_adapt_test.cpp
  pipeline/joint_cli_test.cpp
  pipeline/joint_config_test.cpp
  pipeline/optimize_cli_test.cpp
  pipeline/recording_io_test.cpp
  pipeline/run_cli_test.cpp
  pipeline/study_config_test.cpp
  pipeline/sweep_cli_test.cpp)
add_dependencies(pipeline_tests arthro)
# The report's browser test (ARTHRO_BROWSER_TEST) runs playwright-core from the npm install
# pipeline/ made.
if(ARTHRO_BROWSER_TEST)
  target_sources(pipeline_tests PRIVATE pipeline/report_browser_test.cpp)
endif()
target_compile_definitions(pipeline_tests PRIVATE ARTHRO_WEB_MODULES="${CMAKE_BINARY_DIR}/web/node_modules")

arthro_test(optimize_tests LINK arthro_optimize SOURCES
  optimize/fit_test.cpp
  optimize/implant_objective_test.cpp
  optimize/optimizer_test.cpp
  optimize/sensitivity_test.cpp)

arthro_test(sim_tests LINK arthro_sim SOURCES
  sim/analysis_test.cpp
  sim/cartilage_test.cpp
  sim/equilibrium_test.cpp
  sim/joint_test.cpp
  sim/mass_properties_test.cpp
  sim/threads_test.cpp
  sim/validation_test.cpp
  sim/world_test.cpp)

# ThreadSanitizer over sim/ used from several threads (sweeps and studies build joints, worlds
# and equilibrium energies per thread): sim's sources compiled again with -fsanitize=thread into
# one executable beside the Release build; the libraries under it stay uninstrumented, so a
# race is found where sim/'s own code touches shared memory (a Bullet global, a cache).
# .ci/run builds and runs it; it is not in ctest (the sanitizer's runtime is its own).
if(ARTHRO_TSAN_TESTS)
  find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
  get_target_property(sim_sources arthro_sim SOURCES)
  list(TRANSFORM sim_sources PREPEND ${ARTHRO_ROOT}/sim/)
  add_executable(tsan_tests sim/threads_test.cpp ${sim_sources})
  # The Bullet translation units (sim/CMakeLists.txt's list).
  set_source_files_properties(${ARTHRO_SIM_BULLET_SOURCES} PROPERTIES COMPILE_DEFINITIONS BT_USE_DOUBLE_PRECISION)
  target_compile_options(tsan_tests PRIVATE -fsanitize=thread -g1)
  target_link_options(tsan_tests PRIVATE -fsanitize=thread)
  target_include_directories(tsan_tests SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
  target_link_directories(tsan_tests PRIVATE ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS})
  target_link_libraries(tsan_tests PRIVATE arthro_mesh arthro_common GTest::gtest_main Threads::Threads
    HACD-float64 BulletDynamics-float64 BulletCollision-float64 LinearMath-float64)
endif()

arthro_test(imaging_tests LINK arthro_imaging SOURCES
  imaging/camera_test.cpp
  imaging/goniometer_test.cpp
  imaging/image_io_test.cpp
  imaging/markers_test.cpp
  imaging/triangle_test.cpp)
add_dependencies(imaging_tests arthro)
# image_io_test compares the reader with OpenCV's own (imgcodecs, which the tests link).
target_link_libraries(imaging_tests PRIVATE ${OpenCV_LIBS})
target_include_directories(imaging_tests SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
