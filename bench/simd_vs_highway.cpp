// core/simd.h against Google Highway (Debian libhwy-dev 1.0.3, static dispatch: no foreach_target,
// so HWY_NAMESPACE is the target the compiler flags give). Highway's AVX2 target also requires AES
// and PCLMUL, which x86-64-v3 does not include: under the project's flags alone it compiles for
// SSSE3 (4 lanes); HWY_DISABLE_PCLMUL_AES tells it to assume them, which gives AVX2 (the program
// prints the target; the figures are for both builds). The comparison is on one
// kernel written both ways: the point-light part of the shading light loop (shading/shading.cpp,
// add_light) over 8 points at a time: distance, inverse square with the range window, masks per
// lane, one division and one square root per light, diffuse and a specular lobe (the power is a
// fixed x^8 here: pow_unit is not the vocabulary's test). Checks that both give the same bits, then
// times them; run with interleaving, as the machine is shared:
//
//   g++ -std=c++20 -O3 -DNDEBUG -march=x86-64-v3 -ffp-contract=off -fno-math-errno -DHWY_DISABLE_PCLMUL_AES -I.
//     bench/simd_vs_highway.cpp -o /tmp/simd_vs_highway -lbenchmark_main -lbenchmark -lhwy -lpthread
//   /tmp/simd_vs_highway --benchmark_repetitions=10 --benchmark_enable_random_interleaving=true
//       --benchmark_report_aggregates_only=true
//
// Not part of the CMake build: Highway was measured, not adopted (ARCHITECTURE.md, "SIMD"), and
// the project takes no dependency on it; the figures are in ARCHITECTURE.md.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "core/simd.h"
#include "hwy/highway.h"

namespace {
constexpr int kPoints = 64 * 64;  // one tile
constexpr int kLights = 32;

struct Inputs {
    std::vector<float> p[3], n[3], v[3], kd[3];
    std::vector<float> light_pos[3], light_rad[3];
    float range2 = 0, inv_range2 = 0;
};
struct Outputs {
    std::vector<float> diffuse[3], specular[3];
    explicit Outputs(int n) {
        for (int c = 0; c < 3; ++c) diffuse[c].assign(size_t(n), 0.f), specular[c].assign(size_t(n), 0.f);
    }
};

// A fixed pseudo-random scene: counter-based, so both kernels see the same numbers.
float hash01(uint32_t x) {
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return float(x >> 8) * (1.0f / 16777216.0f);
}
Inputs make_inputs() {
    Inputs in;
    uint32_t k = 1;
    for (int c = 0; c < 3; ++c) {
        for (auto* a : {&in.p[c], &in.n[c], &in.v[c], &in.kd[c]}) a->resize(kPoints);
        in.light_pos[c].resize(kLights);
        in.light_rad[c].resize(kLights);
    }
    for (int i = 0; i < kPoints; ++i)
        for (int c = 0; c < 3; ++c) {
            in.p[c][size_t(i)] = hash01(k++) * 4.0f - 2.0f;
            in.n[c][size_t(i)] = c == 1 ? 0.8f : hash01(k++) - 0.5f;
            in.v[c][size_t(i)] = c == 2 ? 0.9f : hash01(k++) * 0.4f - 0.2f;
            in.kd[c][size_t(i)] = hash01(k++);
        }
    for (int j = 0; j < kLights; ++j)
        for (int c = 0; c < 3; ++c) {
            in.light_pos[c][size_t(j)] = hash01(k++) * 6.0f - 3.0f;
            in.light_rad[c][size_t(j)] = hash01(k++) * 10.0f;
        }
    in.range2 = 2.5f * 2.5f;
    in.inv_range2 = 1.0f / in.range2;
    return in;
}

void shade_own(const Inputs& in, Outputs& out) {
    using namespace obscura::simd;
    for (int i = 0; i < kPoints; i += kLanes) {
        f8 p[3], n[3], v[3], kd[3], dif[3], spec[3];
        for (int c = 0; c < 3; ++c) {
            p[c] = load(&in.p[c][size_t(i)]);
            n[c] = load(&in.n[c][size_t(i)]);
            v[c] = load(&in.v[c][size_t(i)]);
            kd[c] = load(&in.kd[c][size_t(i)]);
            dif[c] = splat(0.f);
            spec[c] = splat(0.f);
        }
        for (int j = 0; j < kLights; ++j) {
            f8 to[3];
            for (int c = 0; c < 3; ++c) to[c] = in.light_pos[c][size_t(j)] - p[c];
            const f8 d2 = dot(to, to);
            m8 lit = (d2 > 1e-12f) & (d2 < in.range2);
            if (!any(lit)) continue;
            const f8 inv_d2 = 1.0f / d2;
            const f8 inv_d = sqrt(d2) * inv_d2;
            f8 l[3];
            for (int c = 0; c < 3; ++c) l[c] = to[c] * inv_d;
            const f8 r2 = d2 * in.inv_range2;
            const f8 window = clamp(1.0f - r2 * r2, 0.0f, 1.0f);
            const f8 attenuation = inv_d2 * (window * window);
            const f8 ndotl = dot(n, l);
            lit &= ndotl > 0.0f;
            if (!any(lit)) continue;
            f8 li[3], h[3];
            for (int c = 0; c < 3; ++c) {
                li[c] = in.light_rad[c][size_t(j)] * attenuation;
                dif[c] += keep(lit, kd[c] * (ndotl * li[c]));
                h[c] = l[c] + v[c];
            }
            const f8 hl2 = dot(h, h), nh = dot(n, h);
            const m8 lobe = lit & (hl2 > 1e-12f) & (nh > 0.0f);
            if (!any(lobe)) continue;
            f8 x = nh * nh / hl2;
            x = x * x;
            x = x * x;
            x = x * x;
            for (int c = 0; c < 3; ++c) spec[c] += keep(lobe, 0.5f * (x * li[c]));
        }
        for (int c = 0; c < 3; ++c) {
            store(&out.diffuse[c][size_t(i)], dif[c]);
            store(&out.specular[c][size_t(i)], spec[c]);
        }
    }
}

namespace hn = hwy::HWY_NAMESPACE;
void shade_highway(const Inputs& in, Outputs& out) {
    const hn::ScalableTag<float> d;  // 8 lanes on AVX2, 4 on SSSE3
    using V = hn::Vec<decltype(d)>;
    const V zero = hn::Zero(d), one = hn::Set(d, 1.0f), tiny = hn::Set(d, 1e-12f), range2 = hn::Set(d, in.range2),
            inv_range2 = hn::Set(d, in.inv_range2), half = hn::Set(d, 0.5f);
    auto dot = [](const V a[3], const V b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    for (int i = 0; i < kPoints; i += int(hn::Lanes(d))) {
        V p[3], n[3], v[3], kd[3], dif[3], spec[3];
        for (int c = 0; c < 3; ++c) {
            p[c] = hn::LoadU(d, &in.p[c][size_t(i)]);
            n[c] = hn::LoadU(d, &in.n[c][size_t(i)]);
            v[c] = hn::LoadU(d, &in.v[c][size_t(i)]);
            kd[c] = hn::LoadU(d, &in.kd[c][size_t(i)]);
            dif[c] = zero;
            spec[c] = zero;
        }
        for (int j = 0; j < kLights; ++j) {
            V to[3];
            for (int c = 0; c < 3; ++c) to[c] = hn::Set(d, in.light_pos[c][size_t(j)]) - p[c];
            const V d2 = dot(to, to);
            auto lit = hn::And(d2 > tiny, d2 < range2);
            if (hn::AllFalse(d, lit)) continue;
            const V inv_d2 = one / d2;
            const V inv_d = hn::Sqrt(d2) * inv_d2;
            V l[3];
            for (int c = 0; c < 3; ++c) l[c] = to[c] * inv_d;
            const V r2 = d2 * inv_range2;
            const V w = one - r2 * r2;  // std::clamp(w, 0, 1)'s comparisons, as simd::clamp
            const V window = hn::IfThenElse(w < zero, zero, hn::IfThenElse(one < w, one, w));
            const V attenuation = inv_d2 * (window * window);
            const V ndotl = dot(n, l);
            lit = hn::And(lit, ndotl > zero);
            if (hn::AllFalse(d, lit)) continue;
            V li[3], h[3];
            for (int c = 0; c < 3; ++c) {
                li[c] = hn::Set(d, in.light_rad[c][size_t(j)]) * attenuation;
                dif[c] = dif[c] + hn::IfThenElseZero(lit, kd[c] * (ndotl * li[c]));
                h[c] = l[c] + v[c];
            }
            const V hl2 = dot(h, h), nh = dot(n, h);
            const auto lobe = hn::And(lit, hn::And(hl2 > tiny, nh > zero));
            if (hn::AllFalse(d, lobe)) continue;
            V x = nh * nh / hl2;
            x = x * x;
            x = x * x;
            x = x * x;
            for (int c = 0; c < 3; ++c) spec[c] = spec[c] + hn::IfThenElseZero(lobe, half * (x * li[c]));
        }
        for (int c = 0; c < 3; ++c) {
            hn::StoreU(dif[c], d, &out.diffuse[c][size_t(i)]);
            hn::StoreU(spec[c], d, &out.specular[c][size_t(i)]);
        }
    }
}

const Inputs& inputs() {
    static const Inputs in = [] {
        Inputs i = make_inputs();
        Outputs a(kPoints), b(kPoints);
        shade_own(i, a);
        shade_highway(i, b);
        for (int c = 0; c < 3; ++c)
            if (std::memcmp(a.diffuse[c].data(), b.diffuse[c].data(), sizeof(float) * kPoints) != 0 ||
                std::memcmp(a.specular[c].data(), b.specular[c].data(), sizeof(float) * kPoints) != 0) {
                std::fprintf(stderr, "simd_vs_highway: the two kernels differ in channel %d\n", c);
                std::exit(1);
            }
        std::fprintf(stderr, "simd_vs_highway: both kernels give the same bits (%d points x %d lights), target %s\n",
                     kPoints, kLights, hwy::TargetName(HWY_TARGET));
        return i;
    }();
    return in;
}

template <void (*Kernel)(const Inputs&, Outputs&)>
void BM_Kernel(benchmark::State& state) {
    const Inputs& in = inputs();
    Outputs out(kPoints);
    for (auto _ : state) {
        Kernel(in, out);
        benchmark::DoNotOptimize(out.diffuse[0].data());
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * kPoints * kLights);
}
BENCHMARK(BM_Kernel<shade_own>)->Name("BM_LightLoop/core_simd");
BENCHMARK(BM_Kernel<shade_highway>)->Name("BM_LightLoop/highway");
}  // namespace
