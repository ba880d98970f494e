find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(spraypath_tests
  test_io.cpp
  test_kdtree.cpp
  test_scan.cpp
  test_synth.cpp
  test_preprocess.cpp
  test_frame.cpp
  test_slicing.cpp
  test_spline.cpp
  test_normals.cpp
  test_path.cpp
  test_plan.cpp
  test_boundary.cpp
  test_clusters.cpp
  test_contour.cpp
  test_edges.cpp
  test_toolpath_io.cpp
  test_spray_model.cpp
  test_spacing.cpp
  test_coating.cpp
  test_heatmap.cpp
  test_clearance.cpp
  test_mesh_sampling.cpp
  test_visibility.cpp
  test_export.cpp
  test_report.cpp
  test_line.cpp
  test_line_runner.cpp
  test_cli.cpp)
target_link_libraries(spraypath_tests PRIVATE spraypath GTest::gtest_main nlohmann_json::nlohmann_json spraypath_build_flags)
target_compile_definitions(spraypath_tests PRIVATE
  SPRAYPATH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  SPRAYPATH_SAMPLES="${PROJECT_SOURCE_DIR}/samples"
  SPRAYPATH_CLI="$<TARGET_FILE:spraypath_cli>")
add_dependencies(spraypath_tests spraypath_cli)
# GCC 12 at -O1 (the sanitizer preset) warns -Wmaybe-uninitialized inside libstdc++'s <regex>
# (std::function in _NFA states), a false positive in the library's own code; the independent
# program readers use <regex>, so only their files are spared it, and only in that build.
if(SPRAYPATH_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_export.cpp test_report.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
gtest_discover_tests(spraypath_tests DISCOVERY_TIMEOUT 60)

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
