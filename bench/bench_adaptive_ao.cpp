// Adaptive ray-traced AO (AoSettings::target_error) against uniform sampling at equal quality.
// Each benchmark reports its time, its mean rays per covered pixel and its RMSE against a
// 2048-sample uniform reference of the same frame. The reference's samples extend the uniform
// runs' (one scrambled Sobol sequence per pixel, so the N-sample set is its prefix) but its error
// is far below theirs; the adaptive batches use scrambles of their own, independent of it.
// Reading: find the uniform N whose RMSE equals adaptive E's and compare the times.
//   build/bin/obscura_bench --benchmark_filter='Adaptive|Uniform'
// Measured (AMD EPYC family 26 model 2, one thread, 320x180, CPU ms; the machine was shared):
//   cornell    uniform 32 / 64 rays: RMSE 0.0219 / 0.0130 (53 / 78 ms); adaptive E = 0.02: 83 rays,
//              RMSE 0.0157 (148 ms), which uniform reaches at about 50 rays (about 66 ms).
//   colonnade  uniform 32 / 64 rays: RMSE 0.0135 / 0.0082 (36 / 74 ms); adaptive E = 0.02: 72 rays,
//              RMSE 0.0099 (119 ms), which uniform reaches at about 49 rays (about 56 ms).
// So on these scenes adaptive sampling costs about 1.5x the rays and 2.1-2.2x the time of
// uniform sampling at equal RMSE: one long scrambled Sobol sequence per pixel converges faster
// (RMSE about N^-0.75 here) than four of a quarter of the length, and that outweighs spending the
// rays where the variance is. What adaptive buys is a calibrated AO.stderr: RMS of error / stderr
// 0.6-1.2, against 0.23-0.43 for the uniform pass's conservative binomial bound.
#include <cmath>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "reference/reference.h"
#include "scene/scene.h"

namespace obscura {
namespace {
const char* const kScenes[] = {"builtin:cornell", "builtin:colonnade"};
constexpr int kReferenceSamples = 2048;

struct AdaptiveFixture {
    Scene scene;
    std::unique_ptr<Frame> frame;  // its G-buffer (Z and N) and view
    std::unique_ptr<RayScene> rays;
    Plane<float> reference;

    explicit AdaptiveFixture(const char* spec) : scene(load_scene(spec)) {
        FrameSettings fs;
        fs.width = 320;
        fs.height = 180;
        fs.buffers = {"Z", "N"};
        frame = std::make_unique<Frame>(scene, fs);
        frame->render();
        rays = std::make_unique<RayScene>(scene, frame->view);
        AoSettings s = settings();
        s.samples = kReferenceSamples;
        Plane<float> se;
        AoStats stats;
        compute_raytraced_ao(*rays, s, frame->view, frame->gb, reference, se, stats);
    }
    AoSettings settings() const {
        AoSettings s;
        s.method = AoMethod::Raytraced;
        s.radius = resolve_scene_effects(scene, {}).ao_radius;  // the scene's extras, else the default, as `render`
        return s;
    }
    double rmse(const Plane<float>& ao) const {
        double sum2 = 0;
        uint64_t n = 0;
        for (size_t i = 0; i < ao.data.size(); ++i) {
            if (!frame->gb.covered(i)) continue;
            const double e = double(ao.data[i]) - double(reference.data[i]);
            sum2 += e * e;
            ++n;
        }
        return n ? std::sqrt(sum2 / double(n)) : 0.0;
    }
};
AdaptiveFixture& adaptive_fixture(int scene) {
    static std::map<int, std::unique_ptr<AdaptiveFixture>> fixtures;
    auto& f = fixtures[scene];
    if (!f) f = std::make_unique<AdaptiveFixture>(kScenes[scene]);
    return *f;
}

void run(benchmark::State& state, const AoSettings& s, AdaptiveFixture& f) {
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 1);
    Plane<float> ao, se;
    AoStats stats;
    RayCounts counts;
    for (auto _ : state) {
        compute_raytraced_ao(*f.rays, s, f.frame->view, f.frame->gb, ao, se, stats, &counts);
        benchmark::DoNotOptimize(ao.data.data());
    }
    state.SetLabel(kScenes[state.range(0)]);
    state.counters["rmse"] = f.rmse(ao);
    // Calibration of AO.stderr: the RMS of (error / claimed stderr); 1 for a calibrated estimate.
    double z2 = 0;
    uint64_t n = 0;
    for (size_t i = 0; i < ao.data.size(); ++i) {
        if (!f.frame->gb.covered(i) || !(se.data[i] > 0.0f)) continue;
        const double e = (double(ao.data[i]) - double(f.reference.data[i])) / double(se.data[i]);
        z2 += e * e;
        ++n;
    }
    state.counters["rms_error_over_stderr"] = n ? std::sqrt(z2 / double(n)) : 0.0;
    state.counters["rays_per_pixel"] = double(counts.occlusion) / double(counts.primary);
    state.counters["Mrays/s"] = benchmark::Counter(double(counts.occlusion) * 1e-6, benchmark::Counter::kIsIterationInvariantRate);
}

// range(0): scene; range(1): samples per pixel.
void BM_UniformAo(benchmark::State& state) {
    AdaptiveFixture& f = adaptive_fixture(int(state.range(0)));
    AoSettings s = f.settings();
    s.samples = int(state.range(1));
    run(state, s, f);
}
BENCHMARK(BM_UniformAo)
    ->ArgsProduct({{0, 1}, {16, 32, 64, 128, 256, 512}})
    ->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);

// range(0): scene; range(1): the target error in thousandths.
void BM_AdaptiveAo(benchmark::State& state) {
    AdaptiveFixture& f = adaptive_fixture(int(state.range(0)));
    AoSettings s = f.settings();
    s.target_error = float(state.range(1)) * 1e-3f;
    run(state, s, f);
}
BENCHMARK(BM_AdaptiveAo)
    ->ArgsProduct({{0, 1}, {40, 20, 10}})
    ->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);
}  // namespace
}  // namespace obscura
