find_package(benchmark REQUIRED)
add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE arthro_pipeline arthro_sim arthro_test_support benchmark::benchmark)
target_compile_definitions(sim_bench PRIVATE ARTHRO_SOURCE_DIR="${ARTHRO_ROOT}")

add_executable(imaging_bench imaging_bench.cpp)
target_link_libraries(imaging_bench PRIVATE arthro_imaging arthro_test_support benchmark::benchmark)

# Two implants a tiny parameter change apart, compared stage by stage (bench/cor_noise.sh).
add_executable(cor_noise cor_noise.cpp)
target_link_libraries(cor_noise PRIVATE arthro_pipeline)

# Solves the equilibrium model from a dynamic recording's poses: more than one rest pose?
add_executable(equilibrium_minima equilibrium_minima.cpp)
target_link_libraries(equilibrium_minima PRIVATE arthro_pipeline)
