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

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(OpenMP REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_library(LZF_LIBRARY NAMES lzf REQUIRED)
find_path(LZF_INCLUDE_DIR NAMES liblzf/lzf.h REQUIRED)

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

# Warnings and sanitizers as an interface target, never as global flags.
add_library(spraypath_build_flags INTERFACE)
target_compile_options(spraypath_build_flags INTERFACE -Wall -Wextra -Wpedantic)
if(SPRAYPATH_SANITIZE)
  target_compile_options(spraypath_build_flags INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(spraypath_build_flags INTERFACE -fsanitize=address,undefined)
endif()

add_library(spraypath
  src/point_cloud.cpp
  src/io.cpp
  src/io_ply.cpp
  src/io_pcd.cpp
  src/io_text.cpp
  src/kdtree.cpp
  src/scan.cpp
  src/synth.cpp
  src/preprocess.cpp
  src/frame.cpp
  src/slicing.cpp
  src/normals.cpp
  src/spline.cpp
  src/path.cpp
  src/plan.cpp
  src/boundary.cpp
  src/clusters.cpp
  src/contour.cpp
  src/edges.cpp
  src/toolpath_io.cpp
  src/spray_model.cpp
  src/spacing.cpp
  src/coating.cpp
  src/heatmap.cpp
  src/motion.cpp
  src/clearance.cpp
  src/mesh_sampling.cpp
  src/visibility.cpp
  src/export.cpp
  src/report.cpp
  src/line.cpp
  src/line_runner.cpp
  src/line_source.cpp
  ${PROJECT_BINARY_DIR}/generated/report_assets.cpp)
add_library(spraypath::spraypath ALIAS spraypath)
target_include_directories(spraypath PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(spraypath PRIVATE ${LZF_INCLUDE_DIR})
target_compile_features(spraypath PUBLIC cxx_std_20)
target_link_libraries(spraypath
  PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX
  PRIVATE $<BUILD_INTERFACE:nanoflann::nanoflann> $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
          $<BUILD_INTERFACE:spraypath_build_flags> fmt::fmt PNG::PNG ${LZF_LIBRARY})
set_target_properties(spraypath PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(spraypath_cli apps/spraypath/main.cpp apps/spraypath/cli.cpp
  apps/spraypath/cmd_info.cpp apps/spraypath/cmd_assemble.cpp apps/spraypath/cmd_synth.cpp
  apps/spraypath/cmd_preprocess.cpp apps/spraypath/cmd_plan.cpp apps/spraypath/cmd_simulate.cpp
  apps/spraypath/cmd_export.cpp apps/spraypath/cmd_report.cpp apps/spraypath/cmd_synth_line.cpp
  apps/spraypath/cmd_line.cpp apps/spraypath/cmd_replay.cpp)
# One command a file to read, one translation unit to build: CLI11 2.1 is header-only and costs
# ~8 s a file (57 s for the tool with a precompiled header, 21 s as one unit on 2 cores).
set_target_properties(spraypath_cli PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
set_target_properties(spraypath_cli PROPERTIES OUTPUT_NAME spraypath)
target_link_libraries(spraypath_cli PRIVATE spraypath fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11
                                            spraypath_build_flags)

install(TARGETS spraypath EXPORT spraypathTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS spraypath_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/spraypath DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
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
