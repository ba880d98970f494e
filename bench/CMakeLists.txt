find_package(benchmark REQUIRED)
add_executable(spraypath_bench bench_io.cpp bench_preprocess.cpp bench_plan.cpp bench_coating.cpp)
target_link_libraries(spraypath_bench PRIVATE spraypath benchmark::benchmark_main spraypath_build_flags)
