cmake_minimum_required(VERSION 3.25)
project(spraypath_consumer LANGUAGES CXX)
# Only the modules it uses (no report, no line mode): each component an imported target.
find_package(spraypath 0.1 REQUIRED COMPONENTS synth pipeline export)
add_executable(consumer main.cpp)
target_compile_features(consumer PRIVATE cxx_std_20)  # designated initialisers
target_link_libraries(consumer PRIVATE spraypath::synth spraypath::pipeline spraypath::export)
