# core: math, planes, counter-based random numbers, parallel tiles, errors, whole-or-nothing file output.
# Depends on no other stage.
add_library(obscura_core STATIC error.cpp file_io.cpp image_io.cpp frame_graph.cpp plane.cpp cpu_features.cpp encoding.cpp)
add_library(obscura::core ALIAS obscura_core)
target_include_directories(obscura_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(obscura_core PUBLIC obscura::flags glm::glm TBB::tbb PRIVATE OpenImageIO::OpenImageIO)
target_compile_definitions(obscura_core PUBLIC GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
