# libFuzzer targets, one per reader and one per other input (tool path, line frames, line
# config). clang only; CI's Clang pass builds them and runs each for 30 s (scripts/fuzz.sh).
#   CXX=clang++ cmake -B build/fuzz -DSPRAYPATH_BUILD_FUZZERS=ON -DSPRAYPATH_BUILD_TESTS=OFF \
#         -DSPRAYPATH_BUILD_BENCHMARKS=OFF && cmake --build build/fuzz
#   ./build/fuzz/fuzz/fuzz_ply -max_total_time=60 corpus_dir
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SPRAYPATH_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
target_compile_options(spraypath PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
target_link_options(spraypath INTERFACE -fsanitize=address,undefined)
foreach(reader ply pcd xyz stl obj profiles detect)
  add_executable(fuzz_${reader} fuzz_readers.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE FUZZ_READER_${reader})
  target_include_directories(fuzz_${reader} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${reader} PRIVATE spraypath fmt::fmt)
endforeach()
foreach(input toolpath frames line_config)
  add_executable(fuzz_${input} fuzz_inputs.cpp)
  target_compile_definitions(fuzz_${input} PRIVATE FUZZ_INPUT_${input})
  target_compile_options(fuzz_${input} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${input} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${input} PRIVATE spraypath fmt::fmt)
endforeach()
