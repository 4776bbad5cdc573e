# python: the `obscura` Python module (pybind11): scenes, frames, and every buffer as a NumPy
# array sharing the frame's memory. Lands in build/python/ (PYTHONPATH=build/python).
# It is built for Debian's /usr/bin/python3, where python3-numpy lives, not for whatever python3
# is first on PATH (a pyenv interpreter, say); pass -DPython3_EXECUTABLE=... to choose another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development NumPy QUIET)
if(Python3_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
endif()
# What cannot be built or run here is still a ctest entry, one that skips (exit 77) saying why:
# a local run shows the skip, and CI, which refuses skips (.ci/run), fails instead of passing
# without the Python tests.
function(obscura_python_skipped name why)
  if(OBSCURA_BUILD_TESTS)
    add_test(NAME ${name} COMMAND sh -c "echo 'skipped: ${why}'; exit 77")
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endfunction()
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT pybind11_FOUND)
  message(STATUS "obscura Python module: skipped (needs pybind11-dev, python3-dev, python3-numpy)")
  obscura_python_skipped(python.module "the Python module was not built: it needs pybind11-dev, python3-dev and python3-numpy (make deps)")
  return()
endif()
message(STATUS "obscura Python module: for ${Python3_EXECUTABLE} (${Python3_VERSION})")

pybind11_add_module(obscura_python MODULE module.cpp frame_binding.cpp ao_binding.cpp)
set_target_properties(obscura_python PROPERTIES OUTPUT_NAME obscura LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(obscura_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(obscura_python PRIVATE obscura::cli obscura::report obscura::study obscura::flags TBB::tbb)

# The pytest suite (Debian python3-pytest) runs from ctest, so `make test` covers it, with the
# examples and the notebook. A suite whose Python packages are missing is not registered (said at
# configure time); make test installs them all (Makefile PACKAGES).
if(NOT OBSCURA_BUILD_TESTS)
  return()
endif()
function(obscura_python_has result)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import ${ARGN}" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(${result} TRUE PARENT_SCOPE)
  else()
    set(${result} FALSE PARENT_SCOPE)
    message(STATUS "obscura Python tests: ${ARGN} not importable by ${Python3_EXECUTABLE}: those tests skip")
  endif()
endfunction()
obscura_python_has(_have_pytest pytest)
obscura_python_has(_have_matplotlib matplotlib)
obscura_python_has(_have_nbconvert "nbconvert, ipykernel, matplotlib")

# Every test gets the module and the command line to compare against.
set(OBSCURA_PYTHON_TEST_ENV
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "OBSCURA_CLI=$<TARGET_FILE:obscura>"
    "OBSCURA_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "MPLBACKEND=Agg" "PYTHONDONTWRITEBYTECODE=1")
# Under the sanitizer preset (make asan) the module carries ASan + UBSan, whose runtimes must be
# loaded before the interpreter starts; CPython's own allocations at exit are not leaks to report.
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=address")
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE _asan OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libubsan.so OUTPUT_VARIABLE _ubsan OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND OBSCURA_PYTHON_TEST_ENV "LD_PRELOAD=${_asan}:${_ubsan}" "ASAN_OPTIONS=detect_leaks=0")
endif()

if(_have_pytest)
  foreach(suite module ao)  # one ctest entry per file, so ctest -j runs them side by side
    add_test(NAME python.${suite}
             COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${suite}.py
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(python.${suite} PROPERTIES ENVIRONMENT "${OBSCURA_PYTHON_TEST_ENV}" TIMEOUT 300)
  endforeach()
else()
  obscura_python_skipped(python.pytest "${Python3_EXECUTABLE} cannot import pytest (python3-pytest; make deps)")
endif()

# The examples a teacher hands out (examples/), each at a small size, and the notebook executed
# end to end by nbconvert (Debian jupyter-nbconvert; its kernel is /usr/bin/python3). Outputs go
# to the build tree, never into the sources.
set(_examples ${PROJECT_SOURCE_DIR}/examples)
if(_have_matplotlib)
  foreach(example buffers:96x72 ao_error_vs_time:96x54 hemisphere_ssao:96x54 forward_vs_deferred:96x54)
    string(REPLACE ":" ";" _parts ${example})
    list(GET _parts 0 _name)
    list(GET _parts 1 _size)
    add_test(NAME python.example.${_name}
             COMMAND ${Python3_EXECUTABLE} ${_examples}/${_name}.py --size ${_size} --out ${PROJECT_BINARY_DIR}/examples)
    set_tests_properties(python.example.${_name} PROPERTIES ENVIRONMENT "${OBSCURA_PYTHON_TEST_ENV}" TIMEOUT 300)
  endforeach()
else()
  obscura_python_skipped(python.examples "${Python3_EXECUTABLE} cannot import matplotlib (python3-matplotlib; make deps)")
endif()
if(_have_nbconvert)
  add_test(NAME python.notebook
           COMMAND ${Python3_EXECUTABLE} -m nbconvert --to notebook --execute ${_examples}/obscura.ipynb
                   --output-dir ${PROJECT_BINARY_DIR}/examples/notebook)
  set_tests_properties(python.notebook PROPERTIES TIMEOUT 300 ENVIRONMENT
                       "${OBSCURA_PYTHON_TEST_ENV};OBSCURA_EXAMPLE_SIZE=96x54;OBSCURA_EXAMPLE_OUT=${PROJECT_BINARY_DIR}/examples/notebook;PYDEVD_DISABLE_FILE_VALIDATION=1")
else()
  obscura_python_skipped(python.notebook "${Python3_EXECUTABLE} cannot import nbconvert, ipykernel and matplotlib (jupyter-nbconvert, python3-notebook; make deps)")
endif()
