find_package(GTest REQUIRED)
include(GoogleTest)

# The suite mirrors src/: tests/<module>/test_<stage>.cpp.
add_executable(spraypath_tests
  core/test_kdtree.cpp
  core/test_diagnostic.cpp
  core/test_stage.cpp
  core/test_threads.cpp
  io/test_io.cpp
  io/test_scan.cpp
  synth/test_synth.cpp
  preprocess/test_preprocess.cpp
  preprocess/test_clusters.cpp
  preprocess/test_mesh_sampling.cpp
  preprocess/test_visibility.cpp
  preprocess/test_scan_neighbours.cpp
  surface/test_frame.cpp
  surface/test_regions.cpp
  surface/test_slicing.cpp
  surface/test_spline.cpp
  surface/test_normals.cpp
  surface/test_path.cpp
  edges/test_boundary.cpp
  edges/test_contour.cpp
  edges/test_edges.cpp
  coating/test_spray_model.cpp
  coating/test_spacing.cpp
  coating/test_coating.cpp
  coating/test_heatmap.cpp
  coating/test_film_optimisation.cpp
  motion/test_clearance.cpp
  motion/test_conveyor.cpp
  motion/test_motion.cpp
  motion/test_zones.cpp
  robot/test_kinematics.cpp
  robot/test_robot_model.cpp
  robot/test_feasibility.cpp
  robot/test_robot_placement.cpp
  robot/test_cycle_time.cpp
  robot/test_belt_reach.cpp
  robot/test_link_clearance.cpp
  robot/test_cell_split.cpp
  robot/test_cell_zones.cpp
  pipeline/test_plan.cpp
  pipeline/test_plan_regions.cpp
  pipeline/test_plan_cell.cpp
  pipeline/test_placement.cpp
  pipeline/test_options_schema.cpp
  pipeline/test_toolpath_io.cpp
  pipeline/test_delivery.cpp
  pipeline/test_simulate.cpp
  export/test_export.cpp
  line/test_line.cpp
  line/test_line_source.cpp
  line/test_line_runner.cpp
  cli/test_cli.cpp)
if(SPRAYPATH_BUILD_REPORT)
  target_sources(spraypath_tests PRIVATE report/test_report.cpp)
endif()
target_include_directories(spraypath_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The suite's own code at -O1 in the dev build (GCC 12: test_plan.cpp 14.4 s instead of 18.5 s at
# -O2): CI builds the suite twice on two cores. Not lower, and not in the sanitizer build: the
# library's inline code instantiated in a test file is what the linker may keep (at -O0 with the
# sanitizers the suite ran ten times slower). A precompiled header of GoogleTest, Eigen, json and
# the planner's headers gained nothing either (a 276 MB .gch: test_diagnostic.cpp 7.8 s, 5.7 s
# without).
target_compile_options(spraypath_tests PRIVATE $<$<CONFIG:RelWithDebInfo>:-O1>)
target_link_libraries(spraypath_tests PRIVATE spraypath GTest::gtest_main nlohmann_json::nlohmann_json spraypath_build_flags)
target_compile_definitions(spraypath_tests PRIVATE
  SPRAYPATH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  SPRAYPATH_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots"
  SPRAYPATH_SAMPLES="${PROJECT_SOURCE_DIR}/samples"
  SPRAYPATH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SPRAYPATH_CLI="$<TARGET_FILE:spraypath_cli>")
add_dependencies(spraypath_tests spraypath_cli)
# GCC 12 at -O1 (the sanitizer preset) warns -Wmaybe-uninitialized inside libstdc++'s <regex>
# (std::function in _NFA states), a false positive in the library's own code; the independent
# program readers use <regex>, so only their files are spared it, and only in that build.
if(SPRAYPATH_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(export/test_export.cpp report/test_report.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
gtest_discover_tests(spraypath_tests DISCOVERY_TIMEOUT 60)

# The layering holds: a source of the surface module that includes a coating header (upward) does
# not compile with the include path the surface module builds with.
add_test(NAME layering_upward_include_fails
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only
          "-I$<JOIN:$<TARGET_PROPERTY:spraypath_surface,INCLUDE_DIRECTORIES>,;-I>"
          ${CMAKE_CURRENT_SOURCE_DIR}/layering/surface_includes_spacing.cpp
  COMMAND_EXPAND_LISTS)
set_tests_properties(layering_upward_include_fails PROPERTIES WILL_FAIL TRUE)
# ... and the same probe without the upward include compiles (so the failure above is the include).
add_test(NAME layering_probe_compiles
  COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only -DSPRAYPATH_PROBE_DOWNWARD_ONLY
          "-I$<JOIN:$<TARGET_PROPERTY:spraypath_surface,INCLUDE_DIRECTORIES>,;-I>"
          ${CMAKE_CURRENT_SOURCE_DIR}/layering/surface_includes_spacing.cpp
  COMMAND_EXPAND_LISTS)

# A consumer project finds the installed package with find_package(spraypath) and links it.
option(SPRAYPATH_TEST_CONSUMER "Test install() + find_package(spraypath) with a tiny consumer" ON)
if(SPRAYPATH_TEST_CONSUMER AND NOT SPRAYPATH_SANITIZE)
  add_test(NAME consumer_find_package
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${PROJECT_BINARY_DIR}
      -DCXX=${CMAKE_CXX_COMPILER}
      -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
endif()
