find_package(benchmark REQUIRED)
add_executable(spraypath_bench bench_io.cpp bench_preprocess.cpp bench_plan.cpp bench_coating.cpp bench_line.cpp bench_robot.cpp)
target_link_libraries(spraypath_bench PRIVATE spraypath benchmark::benchmark_main spraypath_build_flags)
target_compile_definitions(spraypath_bench PRIVATE SPRAYPATH_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")

# The soak run's checker (scripts/soak.sh): line-mode events against the stream's ground truth.
find_package(nlohmann_json REQUIRED)
add_executable(spraypath_soak_check line_soak_check.cpp)
target_link_libraries(spraypath_soak_check PRIVATE fmt::fmt nlohmann_json::nlohmann_json spraypath_build_flags)
