// voxel/: voxelisation against triangle count, and cone-traced AO per pixel (the goal:
// 1M triangles voxelised in under 1 s on 2 threads, linear in triangles).
// Scenes: builtin:spheres without its floor (tests/voxel_test_support.h), n x n UV spheres of
// radius 0.5 at seg = 32 (960 triangles each): n = 8, 16, 32 give 61k, 246k, 983k triangles.
// The voxel size is default_voxel_size(d) for an AO radius d = 0.5 (the spheres' radius): 1/16 m.
//   build/bin/obscura_bench --benchmark_filter=Voxel
#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "tests/ao_test_support.h"
#include "tests/voxel_test_support.h"
#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr double kAoRadius = 0.5;

const Scene& spheres(int n) {
    static std::vector<std::pair<int, Scene>> cache;
    for (const auto& [k, s] : cache)
        if (k == n) return s;
    cache.emplace_back(n, testing::spheres_without_floor("spheres?n=" + std::to_string(n) + "&seg=32"));
    return cache.back().second;
}

// range(0): spheres per side; range(1): threads.
void BM_VoxelizeSpheres(benchmark::State& state) {
    const Scene& scene = spheres(int(state.range(0)));
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
    size_t bytes = 0, bricks = 0;
    for (auto _ : state) {
        const VoxelGrid g = build_voxel_grid(scene, {default_voxel_size(kAoRadius)});
        bytes = g.bytes();
        bricks = g.brick_count();
        benchmark::DoNotOptimize(bytes);
    }
    state.counters["triangles"] = double(scene.triangle_count());
    state.counters["MB"] = double(bytes) * 1e-6;
    state.counters["bricks"] = double(bricks);
    state.counters["ns/triangle"] = benchmark::Counter(double(scene.triangle_count()) * 1e-9,
                                                       benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_VoxelizeSpheres)->Args({8, 2})->Args({16, 2})->Args({32, 1})->Args({32, 2})->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);

// The 16 x 16 field from above at an angle, its depth and normals cast analytically through the
// spheres (ao_test_support.h), 480 x 270; cone_trace_ao_plane over the whole image.
struct TraceFixture {
    VoxelGrid grid;
    testing::Synthetic image;
    TraceFixture() : grid(build_voxel_grid(spheres(16), {default_voxel_size(kAoRadius)})) {
        std::vector<testing::Prim> prims;
        const int n = 16;
        for (int r = 0; r < n; ++r)
            for (int c = 0; c < n; ++c)  // builtin:spheres' layout: x = (c - (n-1)/2) p, z = -r p, resting on y = 0
                prims.push_back({testing::Prim::Sphere, dvec3((c - 0.5 * (n - 1)) * 1.25, 0.5, -r * 1.25), dvec3(0.5, 0, 0)});
        const View view = testing::look_at({0.0, 6.0, 4.0}, {0.0, 0.0, -6.0}, 480, 270);
        image = testing::render(view, prims);
        image.view.zfar = 1e30f;
    }
};

// range(0): cones; range(1): threads.
void BM_VoxelConeTrace(benchmark::State& state) {
    static TraceFixture f;
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
    const View& view = f.image.view;
    size_t covered = 0;
    for (float z : f.image.gb.depth.data) covered += z < 1e29f;
    Plane<float> ao;
    const ConeSettings cs{float(kAoRadius), int(state.range(0))};
    for (auto _ : state) {
        cone_trace_ao_plane(f.grid, view, f.image.gb.depth, f.image.gb.normal, cs, {0, 0, view.width, view.height}, ao);
        benchmark::DoNotOptimize(ao.data.data());
    }
    state.counters["covered_px"] = double(covered);
    state.counters["ns/px"] = benchmark::Counter(double(covered) * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_VoxelConeTrace)->Args({4, 2})->Args({16, 1})->Args({16, 2})->Args({64, 2})->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(1.0);
}  // namespace
}  // namespace obscura
