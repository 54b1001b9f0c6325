find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(arthro_pipeline
  cli.cpp
  config.cpp
  display.cpp
  export_commands.cpp
  implant_commands.cpp
  implant_config.cpp
  imaging_commands.cpp
  joint_commands.cpp
  joint_config.cpp
  optimize_commands.cpp
  recording_io.cpp
  report.cpp
  study_config.cpp
  validate_command.cpp
)
target_link_libraries(arthro_pipeline
  PUBLIC arthro_optimize arthro_imaging arthro_sim arthro_export arthro_mesh arthro_common nlohmann_json::nlohmann_json
  PRIVATE CLI11::CLI11 yaml-cpp Threads::Threads)

add_executable(arthro main.cpp)
target_link_libraries(arthro PRIVATE arthro_pipeline)
