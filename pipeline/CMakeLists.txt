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
  internal/point_study.cpp
  internal/run_report.cpp
  internal/study.cpp
  joint_adapt.cpp
  joint_commands.cpp
  joint_config.cpp
  optimize_commands.cpp
  parameter_table.cpp
  recording_io.cpp
  mesh_commands.cpp
  report.cpp
  run_command.cpp
  run_config.cpp
  sensitivity_command.cpp
  slurm_script.cpp
  study_config.cpp
  sweep_command.cpp
  validate_command.cpp
  web_assets.cpp
)
target_link_libraries(arthro_pipeline
  PUBLIC arthro_optimize arthro_imaging arthro_sim arthro_export arthro_mesh arthro_common nlohmann_json::nlohmann_json
  PRIVATE CLI11::CLI11 yaml-cpp Threads::Threads)

# The report's browser library (pipeline/web/package.json, locked): installed with npm at configure
# time into the build tree and compiled into the binary with the report's own script and style,
# so report.html needs no network when it is viewed and arthro no installed files.
# Without the npm registry: ARTHRO_PLOTLY_JS (and its licence, ARTHRO_PLOTLY_LICENCE) name a
# plotly.js bundle already on disk (plotly.js-dist-min 4.x's plotly.min.js, the version locked in
# package-lock.json), and with ARTHRO_BROWSER_TEST=OFF nothing is installed.
set(ARTHRO_PLOTLY_JS "" CACHE FILEPATH "a plotly.js bundle to embed in report.html instead of the one npm installs (needs ARTHRO_BROWSER_TEST=OFF)")
set(ARTHRO_PLOTLY_LICENCE "" CACHE FILEPATH "the licence text of ARTHRO_PLOTLY_JS")
set(web_src ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(web_dir ${CMAKE_BINARY_DIR}/web)
set(plotly_js ${web_dir}/node_modules/plotly.js-dist-min/plotly.min.js)
set(plotly_licence ${web_dir}/node_modules/plotly.js-dist-min/LICENSE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${web_src}/package-lock.json ${web_src}/report.js ${web_src}/report.css)
file(SHA256 ${web_src}/package-lock.json web_lock_hash)
set(web_install "${web_lock_hash} browser_test=${ARTHRO_BROWSER_TEST}")
if(ARTHRO_PLOTLY_JS)
  if(ARTHRO_BROWSER_TEST)
    message(FATAL_ERROR "ARTHRO_PLOTLY_JS replaces npm's plotly.js, but the browser test needs npm's playwright-core: add -DARTHRO_BROWSER_TEST=OFF")
  endif()
  if(NOT EXISTS "${ARTHRO_PLOTLY_JS}" OR NOT EXISTS "${ARTHRO_PLOTLY_LICENCE}")
    message(FATAL_ERROR "ARTHRO_PLOTLY_JS '${ARTHRO_PLOTLY_JS}' and ARTHRO_PLOTLY_LICENCE '${ARTHRO_PLOTLY_LICENCE}' must both name existing files")
  endif()
  set(plotly_js ${ARTHRO_PLOTLY_JS})
  set(plotly_licence ${ARTHRO_PLOTLY_LICENCE})
  message(STATUS "report.html embeds ${plotly_js} (ARTHRO_PLOTLY_JS); npm is not used")
elseif(NOT EXISTS ${plotly_js} OR NOT web_install STREQUAL "${ARTHRO_WEB_LOCK_HASH}")
  find_program(NPM_PROGRAM npm)
  if(NOT NPM_PROGRAM)
    message(FATAL_ERROR "npm not found: the report's browser library is installed with npm (scripts/install-deps.sh installs it)")
  endif()
  file(COPY ${web_src}/package.json ${web_src}/package-lock.json DESTINATION ${web_dir})
  # Without the browser test only plotly.js is installed (playwright-core is a dev dependency).
  set(npm_omit "")
  if(NOT ARTHRO_BROWSER_TEST)
    set(npm_omit --omit=dev)
  endif()
  execute_process(COMMAND ${NPM_PROGRAM} ci ${npm_omit} --no-audit --no-fund --loglevel=error WORKING_DIRECTORY ${web_dir} RESULT_VARIABLE npm_rc)
  if(NOT npm_rc EQUAL 0 OR NOT EXISTS ${plotly_js})
    message(FATAL_ERROR "npm ci in ${web_dir} failed (exit ${npm_rc}). The report's plotly.js (and the browser test's "
                        "playwright-core) come from the npm registry when the build folder is configured the first time: check that "
                        "it is reachable (`npm ping`; a proxy is set with `npm config set proxy URL`). Once ${web_dir}/node_modules "
                        "exists, reconfiguring needs no network until pipeline/web/package-lock.json changes. "
                        "-DARTHRO_BROWSER_TEST=OFF installs plotly.js alone (no playwright-core, no browser test); "
                        "-DARTHRO_BROWSER_TEST=OFF -DARTHRO_PLOTLY_JS=FILE -DARTHRO_PLOTLY_LICENCE=FILE uses a plotly.js bundle on disk and no npm.")
  endif()
  set(ARTHRO_WEB_LOCK_HASH ${web_install} CACHE INTERNAL "package-lock.json (and browser-test setting) the web folder was installed from")
endif()
file(SHA256 ${plotly_js} h1)
file(SHA256 ${web_src}/report.js h2)
file(SHA256 ${web_src}/report.css h3)
string(SHA256 web_hash "${h1}${h2}${h3}")
set_source_files_properties(web_assets.cpp PROPERTIES
  OBJECT_DEPENDS "${plotly_js};${plotly_licence};${web_src}/report.js;${web_src}/report.css"
  COMPILE_DEFINITIONS "ARTHRO_PLOTLY_JS=\"${plotly_js}\";ARTHRO_PLOTLY_LICENCE=\"${plotly_licence}\";ARTHRO_REPORT_JS=\"${web_src}/report.js\";ARTHRO_REPORT_CSS=\"${web_src}/report.css\";ARTHRO_WEB_HASH=\"${web_hash}\"")

# The program is arthro-core; `arthro` is a launcher that starts it with glibc's huge-page
# tunable set (launcher.cpp says why). Both go in the same folder.
add_executable(arthro_core main.cpp)
set_target_properties(arthro_core PROPERTIES OUTPUT_NAME arthro-core)
target_link_libraries(arthro_core PRIVATE arthro_pipeline)
add_executable(arthro launcher.cpp)
target_link_options(arthro PRIVATE -Wl,--as-needed)  # the C library only
add_dependencies(arthro arthro_core)
