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
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND OR NOT pybind11_FOUND)
  message(STATUS "obscura Python module: skipped (needs pybind11-dev, python3-dev, python3-numpy)")
  return()
endif()
message(STATUS "obscura Python module: for ${Python3_EXECUTABLE} (${Python3_VERSION})")

pybind11_add_module(obscura_python MODULE module.cpp frame_binding.cpp ao_binding.cpp)
set_target_properties(obscura_python PROPERTIES OUTPUT_NAME obscura LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_include_directories(obscura_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(obscura_python PRIVATE obscura_report obscura_study obscura_flags TBB::tbb)

# The pytest suite (Debian python3-pytest) runs from ctest, so `make test` covers it. Each test
# gets the module, the command line to compare against, and ../shared.
if(OBSCURA_BUILD_TESTS)
  set(OBSCURA_PYTHON_TEST_ENV
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "OBSCURA_CLI=$<TARGET_FILE:obscura>"
      "OBSCURA_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "MPLBACKEND=Agg" "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python.module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python.module PROPERTIES ENVIRONMENT "${OBSCURA_PYTHON_TEST_ENV}" TIMEOUT 300)
endif()
