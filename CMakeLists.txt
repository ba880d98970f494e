cmake_minimum_required(VERSION 3.25)
project(spraypath VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Spray-painting robot paths from 3D scans of unknown workpieces")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SPRAYPATH_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(SPRAYPATH_TOP_LEVEL ON)
endif()
option(SPRAYPATH_BUILD_TESTS "Build the GoogleTest suite" ${SPRAYPATH_TOP_LEVEL})
option(SPRAYPATH_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${SPRAYPATH_TOP_LEVEL})
option(SPRAYPATH_BUILD_FUZZERS "Build libFuzzer targets (clang only)" OFF)
option(SPRAYPATH_SANITIZE "Build everything with AddressSanitizer + UBSan" OFF)
option(SPRAYPATH_BUILD_PYTHON "Build the Python module (pybind11-dev, python3-dev, python3-numpy; docs/python.md)" ${SPRAYPATH_TOP_LEVEL})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_library(LZF_LIBRARY NAMES lzf REQUIRED)
find_path(LZF_INCLUDE_DIR NAMES liblzf/lzf.h REQUIRED)

# Warnings and sanitizers as an interface target, never as global flags.
add_library(spraypath_build_flags INTERFACE)
target_compile_options(spraypath_build_flags INTERFACE -Wall -Wextra -Wpedantic)
if(SPRAYPATH_SANITIZE)
  target_compile_options(spraypath_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(spraypath_build_flags INTERFACE -fsanitize=address,undefined)
endif()

# One static library a module, in the order of the data flow; each links only the modules below
# it. Sources live in src/<module>/, public headers in src/<module>/include/spraypath/ (included as
# "spraypath/x.hpp"), so a source that includes a header of a module it does not link does not
# build: the layering is checked by every build, and by the test layering_upward_include_fails.
set(SPRAYPATH_MODULES)
function(spraypath_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPENDS;PRIVATE" ${ARGN})
  add_library(spraypath_${name} ${M_SOURCES})
  add_library(spraypath::${name} ALIAS spraypath_${name})
  target_include_directories(spraypath_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src/${name}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(spraypath_${name} PUBLIC cxx_std_20)
  target_link_libraries(spraypath_${name} PUBLIC ${M_DEPENDS}
                        PRIVATE $<BUILD_INTERFACE:spraypath_build_flags> fmt::fmt ${M_PRIVATE})
  set_target_properties(spraypath_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  install(DIRECTORY src/${name}/include/spraypath DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(SPRAYPATH_MODULES ${SPRAYPATH_MODULES} ${name} PARENT_SCOPE)
endfunction()

spraypath_module(core SOURCES src/core/point_cloud.cpp src/core/stage.cpp src/core/threads.cpp src/core/kdtree.cpp src/core/diagnostic.cpp
  DEPENDS Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE $<BUILD_INTERFACE:nanoflann::nanoflann>)
spraypath_module(io SOURCES src/io/io.cpp src/io/io_ply.cpp src/io/io_pcd.cpp src/io/io_text.cpp src/io/scan.cpp
  DEPENDS spraypath::core PRIVATE ${LZF_LIBRARY} $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
target_include_directories(spraypath_io PRIVATE ${LZF_INCLUDE_DIR})
spraypath_module(preprocess
  SOURCES src/preprocess/preprocess.cpp src/preprocess/clusters.cpp src/preprocess/visibility.cpp
          src/preprocess/mesh_sampling.cpp src/preprocess/scan_neighbours.cpp
  DEPENDS spraypath::core)
spraypath_module(surface
  SOURCES src/surface/frame.cpp src/surface/slicing.cpp src/surface/spline.cpp src/surface/normals.cpp
          src/surface/path.cpp src/surface/regions.cpp
  DEPENDS spraypath::core)
spraypath_module(edges SOURCES src/edges/boundary.cpp src/edges/contour.cpp src/edges/edges.cpp
  DEPENDS spraypath::surface spraypath::preprocess)
spraypath_module(coating
  SOURCES src/coating/spray_model.cpp src/coating/spacing.cpp src/coating/coating.cpp src/coating/coating_geometry.cpp src/coating/heatmap.cpp src/coating/film_optimisation.cpp
  DEPENDS spraypath::edges PRIVATE PNG::PNG)
spraypath_module(motion SOURCES src/motion/motion.cpp src/motion/clearance.cpp src/motion/clearance_repair.cpp src/motion/conveyor.cpp src/motion/brush.cpp src/motion/zones.cpp
  DEPENDS spraypath::surface spraypath::preprocess PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
spraypath_module(robot SOURCES src/robot/kinematics.cpp src/robot/robot_model.cpp src/robot/feasibility.cpp src/robot/cycle_time.cpp src/robot/belt_reach.cpp src/robot/link_clearance.cpp src/robot/cell_split.cpp src/robot/cell_zones.cpp src/robot/robot_placement.cpp
  DEPENDS spraypath::io spraypath::surface spraypath::motion PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
spraypath_module(export
  SOURCES src/export/export.cpp src/export/export_rapid.cpp src/export/export_krl.cpp src/export/export_fanuc.cpp
          src/export/export_urscript.cpp src/export/export_poses_yaml.cpp src/export/export_csv.cpp
  DEPENDS spraypath::motion spraypath::robot)
spraypath_module(pipeline SOURCES src/pipeline/plan.cpp src/pipeline/plan_prepare.cpp src/pipeline/plan_part.cpp
          src/pipeline/plan_raster.cpp src/pipeline/plan_regions.cpp src/pipeline/wall_bands.cpp src/pipeline/plan_finish.cpp src/pipeline/plan_robot.cpp src/pipeline/plan_cell.cpp src/pipeline/cell.cpp src/pipeline/placement.cpp src/pipeline/delivery.cpp src/pipeline/simulate.cpp src/pipeline/options_schema.cpp src/pipeline/options_cli_text.cpp src/pipeline/toolpath_io.cpp src/pipeline/toolpath_read.cpp
  DEPENDS spraypath::io spraypath::coating spraypath::motion spraypath::robot spraypath::export
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
spraypath_module(synth SOURCES src/synth/synth.cpp src/synth/synth_scan.cpp src/synth/synth_rig.cpp src/synth/synth_line.cpp
  src/synth/raycast.cpp DEPENDS spraypath::io)
spraypath_module(line SOURCES src/line/line.cpp src/line/line_frames.cpp src/line/line_config.cpp src/line/line_runner.cpp src/line/line_output.cpp src/line/line_streams.cpp src/line/line_source.cpp
  DEPENDS spraypath::pipeline spraypath::export PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

# The HTML report is the only part that needs three.js (npm); without it everything else builds
# from Debian packages alone, and `spraypath report` / `plan --report` say how to get it.
option(SPRAYPATH_BUILD_REPORT "Build the HTML report (needs three.js from npm: report/)" ON)
if(SPRAYPATH_BUILD_REPORT)
  # The HTML report bundles three.js from the npm package `three` (report/package-lock.json pins it);
  # scripts/setup.sh runs `npm ci` in report/, and so does configuring when node_modules is missing.
  set(SPRAYPATH_THREE_DIR ${PROJECT_SOURCE_DIR}/report/node_modules/three)
  if(NOT EXISTS ${SPRAYPATH_THREE_DIR}/build/three.module.min.js)
    find_program(SPRAYPATH_NPM npm)
    if(SPRAYPATH_NPM)
      execute_process(COMMAND ${SPRAYPATH_NPM} ci --no-audit --no-fund WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/report)
    endif()
    if(NOT EXISTS ${SPRAYPATH_THREE_DIR}/build/three.module.min.js)
      message(FATAL_ERROR "three.js for the HTML report is missing: run 'npm ci' in ${PROJECT_SOURCE_DIR}/report "
                          "(bash scripts/setup.sh installs Node.js and does it)")
    endif()
  endif()
  file(READ ${SPRAYPATH_THREE_DIR}/package.json SPRAYPATH_THREE_PACKAGE)
  string(JSON SPRAYPATH_THREE_VERSION GET "${SPRAYPATH_THREE_PACKAGE}" version)
  file(WRITE ${PROJECT_BINARY_DIR}/generated/three_version.txt "${SPRAYPATH_THREE_VERSION}")
  include(cmake/EmbedFiles.cmake)
  spraypath_embed(${PROJECT_BINARY_DIR}/generated/report_assets.cpp
    reportPage ${PROJECT_SOURCE_DIR}/report/page.html
    threeJs ${SPRAYPATH_THREE_DIR}/build/three.module.min.js
    threeVersion ${PROJECT_BINARY_DIR}/generated/three_version.txt)
  spraypath_module(report SOURCES src/report/report.cpp ${PROJECT_BINARY_DIR}/generated/report_assets.cpp
    DEPENDS spraypath::export spraypath::coating PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)
endif()

# The umbrella: every module built.
add_library(spraypath INTERFACE)
add_library(spraypath::spraypath ALIAS spraypath)
foreach(m IN LISTS SPRAYPATH_MODULES)
  target_link_libraries(spraypath INTERFACE spraypath::${m})
endforeach()

add_executable(spraypath_cli apps/spraypath/main.cpp apps/spraypath/cli.cpp
  apps/spraypath/cmd_info.cpp apps/spraypath/cmd_assemble.cpp apps/spraypath/cmd_synth.cpp
  apps/spraypath/cmd_preprocess.cpp apps/spraypath/cmd_plan.cpp apps/spraypath/cmd_simulate.cpp
  apps/spraypath/cmd_export.cpp apps/spraypath/cmd_report.cpp apps/spraypath/cmd_synth_line.cpp
  apps/spraypath/cmd_line.cpp apps/spraypath/cmd_replay.cpp apps/spraypath/cmd_docs.cpp
  apps/spraypath/cmd_robot.cpp)
# One command a file to read, one translation unit to build: CLI11 2.1 is header-only and costs
# ~8 s a file (57 s for the tool with a precompiled header, 21 s as one unit on 2 cores).
set_target_properties(spraypath_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
set_target_properties(spraypath_cli PROPERTIES OUTPUT_NAME spraypath)
target_link_libraries(spraypath_cli PRIVATE spraypath fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11
                                            spraypath_build_flags)
target_compile_definitions(spraypath_cli PRIVATE SPRAYPATH_HAS_REPORT=$<BOOL:${SPRAYPATH_BUILD_REPORT}>)

set(SPRAYPATH_TARGETS spraypath)
foreach(m IN LISTS SPRAYPATH_MODULES)
  list(APPEND SPRAYPATH_TARGETS spraypath_${m})
endforeach()
install(TARGETS ${SPRAYPATH_TARGETS} EXPORT spraypathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS spraypath_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/spraypath/robots FILES_MATCHING PATTERN "*.json")
install(EXPORT spraypathTargets NAMESPACE spraypath::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spraypath)
configure_package_config_file(cmake/spraypathConfig.cmake.in
  ${PROJECT_BINARY_DIR}/spraypathConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spraypath)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/spraypathConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/spraypathConfig.cmake ${PROJECT_BINARY_DIR}/spraypathConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/spraypath)

if(SPRAYPATH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPRAYPATH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(SPRAYPATH_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
# The Python module (python/): its pytest files run under CTest with the rest. Off under the
# sanitizers (an instrumented module would need an instrumented Python to load into).
if(SPRAYPATH_BUILD_PYTHON AND NOT SPRAYPATH_SANITIZE)
  add_subdirectory(python)
endif()
