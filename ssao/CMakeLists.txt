# ssao: screen-space AO estimators over the G-buffer planes (see ssao.h).
file(GLOB _ssao_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(obscura_ssao STATIC ${_ssao_sources} ssao.h)
set_target_properties(obscura_ssao PROPERTIES LINKER_LANGUAGE CXX)
target_link_libraries(obscura_ssao PUBLIC obscura_gbuffer)
