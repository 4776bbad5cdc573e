# frame: a frame declared as a frame graph over the stages; what runs is what the targets need.
add_library(obscura_frame STATIC frame.cpp planes.cpp passes_raster.cpp passes_gbuffer.cpp passes_lighting.cpp passes_ao.cpp ssaa_resolve.cpp
            inspect_pixel.cpp ao_plan.cpp)
add_library(obscura::frame ALIAS obscura_frame)
target_link_libraries(obscura_frame PUBLIC obscura::shading obscura::ssao obscura::reference)
# The scene's glTF extras under the caller's overrides (scene_effects.h), for every caller.
target_sources(obscura_frame PRIVATE scene_effects.cpp)
# The screen-space AO checked against its radius after rendering (ao_warnings.h).
target_sources(obscura_frame PRIVATE ao_warnings.cpp)
target_link_libraries(obscura_frame PRIVATE nlohmann_json::nlohmann_json)
