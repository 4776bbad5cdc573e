# frame: a frame declared as a frame graph over the stages; what runs is what the targets need.
add_library(obscura_frame STATIC frame.cpp inspect_pixel.cpp)
add_library(obscura::frame ALIAS obscura_frame)
target_link_libraries(obscura_frame PUBLIC obscura::shading obscura::ssao obscura::reference)
