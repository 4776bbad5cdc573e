# reference: Embree ground truth (primary visibility oracle, ray-traced AO). The only stage that links Embree.
file(GLOB _reference_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(obscura_reference STATIC ${_reference_sources})
add_library(obscura::reference ALIAS obscura_reference)
target_link_libraries(obscura_reference PUBLIC obscura::ssao PRIVATE embree)
