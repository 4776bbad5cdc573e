# One GoogleTest executable per file, each registered with ctest through gtest_discover_tests.
include(GoogleTest)
set(OBSCURA_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "The shared scenes and tools beside the repo (tests skip where it is absent)")

# RUNS_OBSCURA: the test runs build/bin/obscura, so building the test builds the command line too.
# A registered test without its source is a configure error, not a test that silently never runs.
function(obscura_test name)
  cmake_parse_arguments(T "RUNS_OBSCURA" "" "LIBS" ${ARGN})
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
    message(FATAL_ERROR "obscura_test(${name}): ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp does not exist")
  endif()
  add_executable(${name} ${name}.cpp test_support.cpp)
  if(T_RUNS_OBSCURA)
    add_dependencies(${name} obscura)
  endif()
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main obscura::flags)
  target_compile_definitions(${name} PRIVATE OBSCURA_SHARED_DIR="${OBSCURA_SHARED_DIR}"
                             OBSCURA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

obscura_test(test_core LIBS obscura::core)
obscura_test(test_args LIBS obscura::cli)
obscura_test(test_frame_graph LIBS obscura::core)
obscura_test(test_gltf_validator LIBS obscura::scene obscura::frame)
obscura_test(test_scene LIBS obscura::scene)
obscura_test(test_uri_safety RUNS_OBSCURA LIBS obscura::scene)
obscura_test(test_output_safety RUNS_OBSCURA LIBS obscura::core OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
obscura_test(test_builtin_scenes LIBS obscura::scene)
obscura_test(test_rasterizer LIBS obscura::rasterizer)
obscura_test(test_conformance LIBS obscura::frame obscura::reference)
obscura_test(test_stability LIBS obscura::frame obscura::reference)
obscura_test(test_gbuffer LIBS obscura::gbuffer)
obscura_test(test_shading LIBS obscura::shading)
obscura_test(test_ssao LIBS obscura::ssao)
obscura_test(test_ao_pipeline LIBS obscura::frame)
obscura_test(test_reference LIBS obscura::reference)
obscura_test(test_pipeline LIBS obscura::frame obscura::reference)
obscura_test(test_forward LIBS obscura::frame)
obscura_test(test_textures LIBS obscura::frame nlohmann_json::nlohmann_json)
obscura_test(test_materials LIBS obscura::frame obscura::reference nlohmann_json::nlohmann_json)
obscura_test(test_warm_frame LIBS obscura::frame)
obscura_test(test_pipelines_cli RUNS_OBSCURA LIBS nlohmann_json::nlohmann_json)
obscura_test(test_cli RUNS_OBSCURA LIBS obscura::core obscura::cli)
obscura_test(test_inspector RUNS_OBSCURA LIBS obscura::inspect OpenImageIO::OpenImageIO)
obscura_test(test_study LIBS obscura::study obscura::cli nlohmann_json::nlohmann_json)
obscura_test(test_profile LIBS obscura::profile nlohmann_json::nlohmann_json)
obscura_test(test_cameras RUNS_OBSCURA LIBS obscura::frame obscura::reference)
obscura_test(test_lights LIBS obscura::shading)
obscura_test(test_lit_closed_form LIBS obscura::frame)

# Golden hashes (tests/golden/): the frame table and plane hashing, shared by test_golden, test_threads
# and golden_generate (`make golden` rewrites tests/golden/frames.txt).
add_library(obscura_golden STATIC golden/golden_frames.cpp)
add_library(obscura::golden ALIAS obscura_golden)
target_include_directories(obscura_golden PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(obscura_golden PUBLIC obscura::frame PkgConfig::XXHASH PRIVATE obscura::flags)
obscura_test(test_golden LIBS obscura::golden)
target_compile_definitions(test_golden PRIVATE OBSCURA_GOLDEN_FILE="${CMAKE_CURRENT_SOURCE_DIR}/golden/frames.txt")
obscura_test(test_threads LIBS obscura::golden)
add_executable(golden_generate golden/golden_generate.cpp)
target_link_libraries(golden_generate PRIVATE obscura::golden obscura::flags)
target_compile_definitions(golden_generate PRIVATE OBSCURA_SHARED_DIR="${OBSCURA_SHARED_DIR}")

# ARCHITECTURE.md's dependency picture against the link graph: at the end of the configure step
# (when every target, python/ included, is defined) each stage's LINK_LIBRARIES go to
# build/link_graph.txt, which tests/check_architecture.py compares with the picture.
set_property(GLOBAL PROPERTY OBSCURA_STAGE_TARGETS obscura_core obscura_scene obscura_rasterizer obscura_gbuffer
             obscura_ssao obscura_reference obscura_shading obscura_frame obscura_inspect obscura_study obscura_report
             obscura obscura_python)
function(obscura_write_link_graph)
  get_property(targets GLOBAL PROPERTY OBSCURA_STAGE_TARGETS)
  set(text "# target: LINK_LIBRARIES, written at configure time for tests/check_architecture.py\n")
  foreach(t ${targets})
    if(TARGET ${t})
      get_target_property(libs ${t} LINK_LIBRARIES)
      if(NOT libs)
        set(libs "")
      endif()
      string(APPEND text "${t}: ${libs}\n")
    endif()
  endforeach()
  file(WRITE ${PROJECT_BINARY_DIR}/link_graph.txt "${text}")
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL obscura_write_link_graph)
add_test(NAME architecture.dependencies
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.py
                 --graph ${PROJECT_BINARY_DIR}/link_graph.txt --doc ${PROJECT_SOURCE_DIR}/ARCHITECTURE.md)
add_test(NAME architecture.self_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.py --self-test)
