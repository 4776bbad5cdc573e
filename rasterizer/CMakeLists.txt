# rasterizer: camera-relative vertex transform, near-plane clipping, fixed-point tile binning and
# coverage with the top-left rule, into a visibility buffer (depth, triangle, barycentrics, count).
add_library(obscura_rasterizer STATIC view.cpp rasterizer.cpp)
add_library(obscura::rasterizer ALIAS obscura_rasterizer)
target_link_libraries(obscura_rasterizer PUBLIC obscura::scene)
