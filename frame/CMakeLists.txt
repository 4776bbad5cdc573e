# frame: a frame declared as a frame graph over the stages; what runs is what the targets need.
add_library(obscura_frame STATIC frame.cpp inspect_pixel.cpp)
target_link_libraries(obscura_frame PUBLIC obscura_shading obscura_ssao obscura_reference)
# The scene's glTF extras under the caller's overrides (scene_effects.h), for every caller.
target_sources(obscura_frame PRIVATE scene_effects.cpp)
target_link_libraries(obscura_frame PRIVATE nlohmann_json::nlohmann_json)
