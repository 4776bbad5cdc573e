# obscura_bench: one Google Benchmark executable (build/bin/obscura_bench, `make bench`) for the
# whole suite. bench_frame.cpp is the frame split by pass; bench_ssao.cpp (screen-space AO) and
# bench_reference.cpp (Embree reference AO; bench_adaptive_ao.cpp: adaptive against uniform) are written separately and join the executable
# whenever they are in the tree. obscura_frame brings ssao, reference, shading, gbuffer,
# rasterizer, scene and core; bench_voxel.cpp links voxel. benchmark_main provides main() and the --benchmark_* flags.
set(OBSCURA_BENCH_SOURCES bench_frame.cpp)
foreach(_src bench_ssao.cpp bench_reference.cpp bench_adaptive_ao.cpp bench_limits.cpp bench_pipelines.cpp bench_gbuffer_format.cpp bench_voxel.cpp)  # bench_limits.cpp: DRAM bandwidth, peak FMA; bench_pipelines.cpp: forward vs deferred
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_src})
    list(APPEND OBSCURA_BENCH_SOURCES ${_src})
  endif()
endforeach()

add_executable(obscura_bench ${OBSCURA_BENCH_SOURCES})
target_link_libraries(obscura_bench PRIVATE obscura::frame obscura::voxel obscura::flags TBB::tbb benchmark::benchmark_main)
