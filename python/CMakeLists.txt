# The Python module `spraypath` (docs/python.md): the native part `_spraypath` built with Debian's
# pybind11 for Debian's Python 3 (-DPython3_EXECUTABLE=... builds it for another interpreter),
# laid out in the build tree as the package it installs as, so that PYTHONPATH=<build>/python
# imports it; `cmake --install` puts it where that Python finds site packages.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)  # Debian's, whose numpy and pytest setup.sh installs
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "the Python module needs pybind11 (Debian: pybind11-dev; bash scripts/setup.sh installs it), "
                      "or configure with -DSPRAYPATH_BUILD_PYTHON=OFF")
endif()

set(SPRAYPATH_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/spraypath)
pybind11_add_module(spraypath_python MODULE spraypath_module.cpp)
target_link_libraries(spraypath_python PRIVATE spraypath::pipeline spraypath::synth spraypath_build_flags fmt::fmt)
set_target_properties(spraypath_python PROPERTIES OUTPUT_NAME _spraypath LIBRARY_OUTPUT_DIRECTORY ${SPRAYPATH_PYTHON_DIR})
set(SPRAYPATH_PYTHON_FILES __init__.py __init__.pyi py.typed)
foreach(f ${SPRAYPATH_PYTHON_FILES})
  configure_file(spraypath/${f} ${SPRAYPATH_PYTHON_DIR}/${f} COPYONLY)
endforeach()

set(SPRAYPATH_PYTHON_INSTALL_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages/spraypath
    CACHE PATH "where cmake --install puts the Python package, under the prefix (Debian's Python finds /usr/local/lib/python3.X/dist-packages)")
install(TARGETS spraypath_python LIBRARY DESTINATION ${SPRAYPATH_PYTHON_INSTALL_DIR})
list(TRANSFORM SPRAYPATH_PYTHON_FILES PREPEND spraypath/)
install(FILES ${SPRAYPATH_PYTHON_FILES} DESTINATION ${SPRAYPATH_PYTHON_INSTALL_DIR})

if(SPRAYPATH_BUILD_TESTS)
  # One CTest test per pytest file, run by Debian's pytest against the package in the build tree.
  file(GLOB SPRAYPATH_PYTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${SPRAYPATH_PYTESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(python.${name} PROPERTIES ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SPRAYPATH_CLI=$<TARGET_FILE:spraypath_cli>;SPRAYPATH_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
