# frame: a frame declared as a frame graph over the stages; what runs is what the targets need.
add_library(obscura_frame STATIC frame.cpp planes.cpp passes_raster.cpp passes_gbuffer.cpp passes_lighting.cpp ssaa_resolve.cpp
            inspect_pixel.cpp)
target_link_libraries(obscura_frame PUBLIC obscura_shading obscura_ssao obscura_reference)
