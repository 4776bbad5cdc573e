# voxel: a Scene's triangles as a conservative occupancy grid with a coverage pyramid, and AO by
# cones traced through it. The frame calls it; it reads only the scene and the view.
add_library(obscura_voxel STATIC voxelize.cpp mips.cpp cone_trace.cpp)
add_library(obscura::voxel ALIAS obscura_voxel)
target_link_libraries(obscura_voxel PUBLIC obscura::scene obscura::rasterizer)
