# shading: the one Blinn-Phong function every pipeline calls, deferred shading over the G-buffer, tonemapping.
add_library(obscura_shading STATIC shading.cpp)
target_link_libraries(obscura_shading PUBLIC obscura_gbuffer)
