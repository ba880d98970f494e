# libFuzzer targets, one per reader and one per other input (tool path, line frames, line
# config, robot model, conveyor, brushes, scan rig, zones, plan configuration). clang only.
# scripts/fuzz.sh SECONDS runs them all instrumented and minimises what they found into corpus/.
#   CXX=clang++ cmake -B build/fuzz -DSPRAYPATH_BUILD_FUZZERS=ON -DSPRAYPATH_BUILD_TESTS=OFF \
#         -DSPRAYPATH_BUILD_BENCHMARKS=OFF && cmake --build build/fuzz
#   ./build/fuzz/fuzz/fuzz_ply -max_total_time=60 corpus_dir
# The asan preset builds them too, over its sanitized library left uninstrumented for coverage
# (SPRAYPATH_FUZZ_INSTRUMENT=OFF: the tests run at full speed), and CTest runs each of the sixteen
# for SPRAYPATH_FUZZ_SECONDS (2 s in the preset: its seeds in fuzz/corpus/ replayed and a moment
# of fuzzing; scripts/fuzz.sh fuzzes by the hour).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SPRAYPATH_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
option(SPRAYPATH_FUZZ_INSTRUMENT "Instrument the library for libFuzzer's coverage feedback" ON)
set(SPRAYPATH_FUZZ_SECONDS 30 CACHE STRING "How long CTest runs each seeded fuzz target, s")
if(SPRAYPATH_FUZZ_INSTRUMENT)
  foreach(m IN LISTS SPRAYPATH_MODULES)
    # Undefined behaviour stops the run (as in the asan preset): recovered, libFuzzer only logs it.
    target_compile_options(spraypath_${m} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined)
  endforeach()
  target_link_options(spraypath INTERFACE -fsanitize=address,undefined)
endif()
function(spraypath_fuzzer name source define)
  add_executable(fuzz_${name} ${source})
  target_compile_definitions(fuzz_${name} PRIVATE ${define})
  target_include_directories(fuzz_${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/io)  # the readers by format (io_internal.hpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE spraypath fmt::fmt)
endfunction()
foreach(reader ply pcd xyz stl obj profiles detect)
  spraypath_fuzzer(${reader} fuzz_readers.cpp FUZZ_READER_${reader})
endforeach()
set(SPRAYPATH_FUZZ_INPUTS toolpath frames line_config robot conveyor brushes rig zones plan_config)
foreach(input ${SPRAYPATH_FUZZ_INPUTS})
  spraypath_fuzzer(${input} fuzz_inputs.cpp FUZZ_INPUT_${input})
endforeach()
# CTest runs every target for SPRAYPATH_FUZZ_SECONDS from its seeds in fuzz/corpus/<target>/ (new
# inputs go to the build folder, a crash to crash_<target>_*).
if(SPRAYPATH_BUILD_TESTS)
  foreach(target ply pcd xyz stl obj profiles detect ${SPRAYPATH_FUZZ_INPUTS})
    set(found ${CMAKE_CURRENT_BINARY_DIR}/corpus_${target})
    file(MAKE_DIRECTORY ${found})
    add_test(NAME fuzz_${target}
             COMMAND fuzz_${target} ${found} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target}
                     -max_total_time=${SPRAYPATH_FUZZ_SECONDS} -max_len=8192 -timeout=10 -rss_limit_mb=2048
                     -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/crash_${target}_)
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 300)
  endforeach()
endif()
