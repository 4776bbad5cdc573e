// The Embree reference pass against raw Embree on the same rays. The reference pass generates
// its rays (primary ray per pixel, offset, scrambled Sobol directions), traces them with
// rtcOccluded1M and reduces the hits; the raw pass only traces the identical, pre-generated
// rays (generate_ao_rays) with the same call size and tile partition. Target: reference >= 85%
// of raw throughput. Scene: a floor with a 8 x 8 grid of tessellated spheres (~263k triangles,
// between limits.md's spheres100k and spheres1m), seen from above at an angle.
#include <cmath>
#include <memory>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "tests/ao_test_support.h"

namespace obscura {
namespace {
constexpr double kPi = 3.14159265358979323846;

void add_mesh(Scene& s, const std::vector<dvec3>& p, const std::vector<uint32_t>& idx) {
    uint32_t base = uint32_t(s.positions.size());
    uint32_t object = s.triangle_object.empty() ? 0u : s.triangle_object.back() + 1u;
    for (const dvec3& v : p) {
        s.positions.push_back(v);
        s.normals.push_back(vec3(0, 1, 0));
    }
    for (size_t i = 0; i < idx.size(); i += 3) {
        for (int k = 0; k < 3; ++k) s.indices.push_back(base + idx[i + size_t(k)]);
        s.triangle_material.push_back(0);
        s.triangle_object.push_back(object);
    }
}

void add_sphere(Scene& s, dvec3 c, double r, int lat, int lon) {
    std::vector<dvec3> p;
    std::vector<uint32_t> idx;
    for (int j = 0; j <= lat; ++j)
        for (int k = 0; k <= lon; ++k) {
            double phi = kPi * j / lat, th = 2.0 * kPi * k / lon;
            p.push_back(c + r * dvec3(std::sin(phi) * std::cos(th), -std::cos(phi), std::sin(phi) * std::sin(th)));
        }
    for (int j = 0; j < lat; ++j)
        for (int k = 0; k < lon; ++k) {
            uint32_t a = uint32_t(j * (lon + 1) + k), b = a + 1, cc = a + uint32_t(lon + 1), d = cc + 1;
            if (j > 0) idx.insert(idx.end(), {a, b, d});
            if (j < lat - 1) idx.insert(idx.end(), {a, d, cc});
        }
    add_mesh(s, p, idx);
}

struct Fixture {
    Scene scene;
    View view;
    std::unique_ptr<RayScene> rays;
    GBuffer gb;
    AoSettings settings;
    AoRayBatch batch;

    Fixture() {
        scene.materials.push_back(Material{});
        const double e = 50.0;
        add_mesh(scene, {{-e, 0, -e}, {-e, 0, e}, {e, 0, e}, {e, 0, -e}}, {0, 1, 2, 0, 2, 3});
        for (int i = 0; i < 8; ++i)
            for (int j = 0; j < 8; ++j) add_sphere(scene, dvec3(i - 3.5, 0.45, j - 3.5), 0.45, 32, 64);

        view.width = 256;
        view.height = 256;
        view.eye = dvec3(0.0, 5.0, 7.0);
        view.forward = glm::normalize(vec3(0.0f, -5.0f, -7.0f));
        view.up = glm::normalize(vec3(0, 1, 0) - glm::dot(vec3(0, 1, 0), view.forward) * view.forward);
        view.right = glm::cross(view.forward, view.up);
        view.tan_half_x = view.tan_half_y = std::tan(0.5f * 50.0f * float(kPi) / 180.0f);
        view.znear = 1e-3f;
        view.zfar = 1e4f;
        rays = std::make_unique<RayScene>(scene, view);

        gb = testing::trace_gbuffer(*rays, view);  // Z and N from the reference's own primary rays
        settings.method = AoMethod::Raytraced;
        settings.samples = 64;
        settings.radius = 1.0f;  // "short" tfar, about a tenth of the visible scene
        batch = generate_ao_rays(*rays, settings, view, gb);
    }
};
Fixture& fixture() {
    static Fixture f;
    return f;
}

void BM_ReferenceAo(benchmark::State& state) {
    Fixture& f = fixture();
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
    Plane<float> ao, se;
    AoStats stats;
    RayCounts counts;
    for (auto _ : state) {
        compute_raytraced_ao(*f.rays, f.settings, f.view, f.gb, ao, se, stats, &counts);
        benchmark::DoNotOptimize(ao.data.data());
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(counts.occlusion));
    state.counters["Mrays/s"] = benchmark::Counter(double(counts.occlusion) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["triangles"] = double(f.rays->triangle_count());
}
BENCHMARK(BM_ReferenceAo)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_RawEmbreeOcclusion(benchmark::State& state) {
    Fixture& f = fixture();
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
    for (auto _ : state) {
        state.PauseTiming();
        reset_ao_rays(f.batch);
        state.ResumeTiming();
        trace_ao_rays_raw(*f.rays, f.batch);
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(f.batch.rays.size()));
    state.counters["Mrays/s"] = benchmark::Counter(double(f.batch.rays.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RawEmbreeOcclusion)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Both passes alternated in one benchmark, so that a burst of load from other processes hits
// both alike; reports the ratio of the best times.
void BM_ReferenceOverRaw(benchmark::State& state) {
    Fixture& f = fixture();
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
    Plane<float> ao, se;
    AoStats stats;
    double best_ref = 1e30, best_raw = 1e30;
    for (auto _ : state) {
        Stopwatch a;
        compute_raytraced_ao(*f.rays, f.settings, f.view, f.gb, ao, se, stats);
        best_ref = std::min(best_ref, a.ms());
        reset_ao_rays(f.batch);
        Stopwatch b;
        trace_ao_rays_raw(*f.rays, f.batch);
        best_raw = std::min(best_raw, b.ms());
    }
    state.counters["ref_Mrays/s"] = double(f.batch.rays.size()) / (best_ref * 1e3);
    state.counters["raw_Mrays/s"] = double(f.batch.rays.size()) / (best_raw * 1e3);
    state.counters["ref/raw"] = best_raw / best_ref;
}
BENCHMARK(BM_ReferenceOverRaw)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(6);
}  // namespace
}  // namespace obscura
