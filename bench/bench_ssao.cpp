// Screen-space AO at 1920x1080 on a synthetic G-buffer (floor, spheres, boxes; sky at the top),
// each method at 4..64 samples on 1 and 2 threads. Links obscura_ssao and benchmark::benchmark.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "frame/frame.h"
#include "gbuffer/gbuffer.h"
#include "scene/scene.h"
#include "ssao/ssao.h"

namespace {
using namespace obscura;

struct Scene1080 {
    View view;
    GBuffer gb;
    Plane<float> direct[3];
};

// Ray casts a floor (y = 0) with a row of spheres and boxes through every pixel centre.
const Scene1080& scene() {
    static const Scene1080 s = [] {
        Scene1080 s;
        const int w = 1920, h = 1080;
        View& v = s.view;
        v.width = w; v.height = h; v.eye = dvec3(0, 2.0, 6.0);
        v.forward = glm::normalize(vec3(0, -0.35f, -1));
        v.right = glm::normalize(glm::cross(v.forward, vec3(0, 1, 0)));
        v.up = glm::cross(v.right, v.forward);
        v.tan_half_y = std::tan(0.5f * 1.0471976f);
        v.tan_half_x = v.tan_half_y * float(w) / float(h);
        GBuffer& gb = s.gb;
        gb.width = w; gb.height = h; gb.background_depth = 1e30f;
        gb.depth = Plane<float>(w, h, 1e30f);
        for (int c = 0; c < 3; ++c) {
            gb.normal[c] = Plane<float>(w, h); gb.albedo[c] = Plane<float>(w, h, 0.7f); s.direct[c] = Plane<float>(w, h, 0.5f);
        }
        struct Sphere { dvec3 c; double r; };
        struct Box { dvec3 lo, hi; };
        std::vector<Sphere> spheres;
        std::vector<Box> boxes;
        for (int i = -4; i <= 4; ++i) {
            spheres.push_back({dvec3(i * 1.3, 0.5, -1.0 - (i & 1)), 0.5});
            boxes.push_back({dvec3(i * 1.6 - 0.4, 0, -4.5), dvec3(i * 1.6 + 0.4, 0.3 + 0.2 * ((i + 4) % 3), -3.7)});
        }
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                vec3 r = v.unproject(float(x) + 0.5f, float(y) + 0.5f, 1.0f);
                dvec3 d = dvec3(v.right) * double(r.x) + dvec3(v.up) * double(r.y) + dvec3(v.forward), o = v.eye;
                double best = 1e300; dvec3 n(0.0);
                if (d.y < 0) { best = -o.y / d.y; n = dvec3(0, 1, 0); }
                for (const Sphere& sp : spheres) {
                    dvec3 oc = o - sp.c;
                    double b = glm::dot(oc, d), a = glm::dot(d, d), c = glm::dot(oc, oc) - sp.r * sp.r, disc = b * b - a * c;
                    if (disc < 0) continue;
                    double t = (-b - std::sqrt(disc)) / a;
                    if (t > 1e-6 && t < best) { best = t; n = glm::normalize(o + t * d - sp.c); }
                }
                for (const Box& bx : boxes) {
                    double t0 = -1e300, t1 = 1e300; int axis = 0;
                    for (int i = 0; i < 3; ++i) {
                        double ta = (bx.lo[i] - o[i]) / d[i], tb = (bx.hi[i] - o[i]) / d[i];
                        if (ta > tb) std::swap(ta, tb);
                        if (ta > t0) { t0 = ta; axis = i; }
                        t1 = std::min(t1, tb);
                    }
                    if (t0 <= t1 && t0 > 1e-6 && t0 < best) { best = t0; n = dvec3(0.0); n[axis] = d[axis] > 0 ? -1 : 1; }
                }
                if (best > 1e299) continue;
                gb.depth.at(x, y) = float(best);
                for (int c = 0; c < 3; ++c) gb.normal[c].at(x, y) = float(n[c]);
            }
        return s;
    }();
    return s;
}

void BM_Ssao(benchmark::State& state) {
    const Scene1080& s = scene();
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(2)));
    AoSettings settings;
    settings.method = AoMethod(state.range(0));
    settings.samples = int(state.range(1));
    settings.radius = 0.5f;
    settings.blur_radius = 2;
    AoInputs in;
    in.ambient = vec3(0.3f);
    for (int c = 0; c < 3; ++c) in.direct_radiance[c] = &s.direct[c];
    AoOutput out;
    AoStats stats;
    for (auto _ : state) {
        compute_screen_space_ao(settings, s.view, s.gb, in, out, stats);
        benchmark::DoNotOptimize(out.ao.data.data());
    }
    state.SetLabel(std::string(ao_method_name(settings.method)) + " taps=" + std::to_string(stats.samples_per_pixel));
    const double pixels = double(s.gb.width) * double(s.gb.height);
    state.counters["pixels/s"] = benchmark::Counter(pixels * double(state.iterations()), benchmark::Counter::kIsRate);
    state.counters["samples/s"] =
        benchmark::Counter(double(stats.pixels) * stats.samples_per_pixel * double(state.iterations()), benchmark::Counter::kIsRate);
}

void args(benchmark::internal::Benchmark* b) {
    for (AoMethod m : kAoMethods) {
        if (!is_screen_space(m)) continue;
        for (int n : {4, 8, 16, 32, 64})
            for (int t : {1, 2}) b->Args({int64_t(m), n, t});
    }
    b->ArgNames({"method", "samples", "threads"});
}
BENCHMARK(BM_Ssao)->Apply(args)->UseRealTime()->Unit(benchmark::kMillisecond);

// The planar-tile rule on rasterized scenes: the G-buffer of builtin:plane / builtin:colonnade at
// 1920x1080 (their own cameras) is rendered once through Frame, then the AO pass alone is timed with
// AoSettings::skip_planar_tiles on and off. Counter tiles_planar = tiles the rule skipped (of 510).
const Frame& scene_frame(int which) {
    static std::unique_ptr<Scene> scenes[2];
    static std::unique_ptr<Frame> frames[2];
    if (!frames[which]) {
        scenes[which] = std::make_unique<Scene>(load_scene(which == 0 ? "builtin:plane" : "builtin:colonnade"));
        FrameSettings fs;
        fs.width = 1920;
        fs.height = 1080;
        fs.buffers = {"Z", "N"};
        frames[which] = std::make_unique<Frame>(*scenes[which], fs);
        frames[which]->render();
    }
    return *frames[which];
}

void BM_SsaoPlanarSkip(benchmark::State& state) {
    const Frame& f = scene_frame(int(state.range(0)));
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(3)));
    AoSettings settings;
    settings.method = AoMethod(state.range(1));
    settings.samples = 16;
    settings.radius = 0.5f;
    settings.skip_planar_tiles = state.range(2) != 0;
    AoInputs in;
    AoOutput out;
    AoStats stats;
    for (auto _ : state) {
        compute_screen_space_ao(settings, f.view, f.gb, in, out, stats);
        benchmark::DoNotOptimize(out.ao.data.data());
    }
    state.SetLabel(std::string(state.range(0) == 0 ? "plane " : "colonnade ") + ao_method_name(settings.method));
    state.counters["tiles_planar"] = double(stats.tiles_planar);
    state.counters["tiles_skipped"] = double(stats.tiles_skipped);
}
void skip_args(benchmark::internal::Benchmark* b) {
    for (int scene : {0, 1})
        for (AoMethod m : {AoMethod::Hemisphere, AoMethod::Gtao})
            for (int skip : {0, 1}) b->Args({scene, int64_t(m), skip, 2});
    b->ArgNames({"scene", "method", "skip", "threads"});
}
BENCHMARK(BM_SsaoPlanarSkip)->Apply(skip_args)->UseRealTime()->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
