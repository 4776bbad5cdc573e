# voxel: a Scene's triangles as a conservative occupancy grid with a coverage pyramid, and AO by
# cones traced through it. It reads only the scene and the view (no frame pass calls it yet).
add_library(obscura_voxel STATIC voxelize.cpp mips.cpp cone_trace.cpp)
add_library(obscura::voxel ALIAS obscura_voxel)
target_link_libraries(obscura_voxel PUBLIC obscura::scene obscura::rasterizer)
