# ssao: screen-space AO estimators over the G-buffer planes (see ssao.h).
file(GLOB _ssao_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(obscura_ssao STATIC ${_ssao_sources} ssao.h ao_settings.h ssao_internal.h)
add_library(obscura::ssao ALIAS obscura_ssao)
set_target_properties(obscura_ssao PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(obscura_ssao PUBLIC obscura::gbuffer)
# -fno-trapping-math changes no result (no fast-math: every operation still rounds as written); it
# only tells GCC that floating-point operations raise no traps we care about, so the lane loops'
# selects (a ? x * y : 0) are if-converted and vectorised. The lane loops combine comparisons with
# the non-short-circuit & on purpose (no branches), hence -Wno-parentheses.
target_compile_options(obscura_ssao PRIVATE -fno-trapping-math -Wno-parentheses)
