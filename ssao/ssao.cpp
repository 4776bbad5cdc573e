// Screen-space ambient occlusion: five estimators of the occluded fraction O over the G-buffer.
//
// Layout of the work. make_ao_frame_constants builds the per-frame constants once (sample tables
// and the 4x4 noise tile); then two stages, each tile-parallel over a window of the input (the
// whole of it, or the screen inside a guard band): estimate_ao (O raw, and for SSDO its colour
// planes, over the window grown by the blur's reach) and blur_ao, a separable depth-aware blur
// (ao). compute_screen_space_ao runs both. The estimators are in point_estimators.cpp (crytek, hemisphere, ssdo) and
// horizon_estimators.cpp (hbao, gtao), the blur in blur.cpp, the rule that skips planar tiles in
// planar_tiles.cpp; ssao_internal.h has what they share (the batch of 8 pixels, the depth taps).
//
// Conventions shared by every method:
//  * View space as rasterizer/view.h: x right, y up, z = positive depth. A pixel's position is
//    reconstructed from its depth at the pixel centre with View::unproject's formula, but with
//    px * (2 / w) for its px / w * 2 (AoPassInputs::inv_w2). The world position planes are never
//    read: they lose precision far from the origin.
//  * Background (depth >= gb.background_depth, or depth not finite or <= 0): O = 0, and as a
//    sample it is infinitely far, so it never occludes anything.
//  * A sample that projects off-screen (or behind the camera) is unoccluded: the screen has no
//    information there, and darkening every border would be worse than missing occluders.
//  * A pixel whose normal is zero-length or not finite gets O = 0, as does every pixel when the
//    radius is 0, negative, not finite, or so small that its square underflows below the smallest
//    normal float (the kernels divide by d^2, and no occluder fits in such a ball: O = 0 is exact).
//    Outputs are clamped to [0, 1] and never NaN or Inf.
//  * Random numbers come only from core/random.h: the sample tables are keyed on
//    (0, 0, sample index, stream) and the per-pixel noise on (x mod 4, y mod 4, component, stream),
//    so every pass is a pure function of its inputs, bit-identical for any thread count.
//  * The blur (every method): separable, taps -r..r with weight 1/2 at both ends, so on a flat
//    region it averages each of a 2r-periodic pattern's phases exactly once: blur_radius 2 (5x5)
//    removes the 4x4 noise tile exactly. Taps are weighted by the distance of the tap's surface
//    point from the centre pixel's tangent plane and by the agreement of the normals, so the blur
//    does not cross silhouettes or creases. blur_radius 0: ao is a copy of ao_raw.
#include "ssao/ssao.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <vector>

#include "core/check.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "ssao/ssao_internal.h"

namespace obscura {
using namespace ssao_detail;
namespace {
// Streams of random01, one per use, so no two uses share numbers.
enum Stream : uint32_t {
    kStreamKernel = 0x5a0c0001u,
    kStreamKernelLength = 0x5a0c0002u,
    kStreamNoise = 0x5a0c0003u,
    kStreamStep = 0x5a0c0004u,
};

void ensure(Plane<float>& p, int w, int h) {
    if (p.width != w || p.height != h || p.data.size() != size_t(w) * size_t(h)) p = Plane<float>(w, h);
}

// The pass's statistics from its per-tile state (0 no covered pixel, 1 estimated, 2 planar,
// skipped) and covered-pixel counts, summed in tile order.
// The block summaries of a w x h image, one whole-width band of block rows per task (see
// summarize_blocks: whole rows are contiguous reads).
void summarize_all_blocks(const AoPassInputs& pass, int w, int h, int bw, int bh, float* blocks) {
    parallel_for_each_index(bh, [&](int by) { summarize_blocks(pass, TileRect{0, by * kBlock, w, std::min(h, (by + 1) * kBlock)}, bw, blocks); });
}

void sum_tile_stats(const uint8_t* tile_state, const uint64_t* tile_pixels, int tiles, int taps, AoStats& stats) {
    stats.tiles_skipped = 0;
    stats.tiles_planar = 0;
    stats.pixels = 0;
    for (int t = 0; t < tiles; ++t) {
        stats.tiles_skipped += tile_state[t] != 1 ? 1 : 0;
        stats.tiles_planar += tile_state[t] == 2 ? 1 : 0;
        stats.pixels += tile_pixels[t];
    }
    stats.samples_per_pixel = taps;
}
}  // namespace

AoMethod parse_ao_method(const std::string& name) {
    static const std::pair<const char*, AoMethod> table[] = {
        {"none", AoMethod::None},       {"crytek", AoMethod::Crytek}, {"hemisphere", AoMethod::Hemisphere},
        {"hbao", AoMethod::Hbao},       {"gtao", AoMethod::Gtao},     {"ssdo", AoMethod::Ssdo},
        {"raytraced", AoMethod::Raytraced}, {"hybrid", AoMethod::Hybrid}};
    for (const auto& [n, m] : table)
        if (name == n) return m;
    throw Error("unknown AO method '" + name + "' (valid: none, crytek, hemisphere, hbao, gtao, ssdo, raytraced, hybrid)");
}

std::string out_of_range_message(const IntRange& r, const std::string& value, const std::string& context) {
    return std::string(r.flag) + ": expected a whole number from " + std::to_string(r.lo) + " to " + std::to_string(r.hi) +
           (context.empty() ? "" : " " + context) + ", got '" + value + "'";
}

std::string not_positive_message(const char* flag, const char* what, const std::string& value) {
    return std::string(flag) + ": expected a positive number (" + what + "), got '" + value + "'";
}

void check_ao_settings(const AoSettings& s) {
    auto text = [](float v) {
        char b[32];
        std::snprintf(b, sizeof b, "%g", double(v));
        return std::string(b);
    };
    auto require_positive = [&](const char* flag, const char* what, float v, bool zero_is_default) {
        if (!positive_finite(v) && !(zero_is_default && v == 0.0f)) throw Error(not_positive_message(flag, what, text(v)));
    };
    if (s.method != AoMethod::None) require_positive("--ao-radius", "world units", s.radius, false);
    require_positive("--ao-thickness", "world units", s.thickness, true);
    require_positive("--ao-layer-separation", "world units", s.layer_separation, true);
    require_positive("--ao-target-error", "a standard error of O", s.target_error, true);
    auto require = [](const IntRange& r, int v, const std::string& context = "") {
        if (!r.contains(v)) throw Error(out_of_range_message(r, std::to_string(v), context));
    };
    if (s.method != AoMethod::None) require(ao_samples_range(s.method), s.samples, std::string("for --ao ") + ao_method_name(s.method));
    require(kAoHybridRaysRange, s.hybrid_rays);
    require(kAoMaxSamplesRange, s.max_samples);
    require(kAoLayersRange, s.layers);
    if (s.guard_band != kAoGuardBandAuto) require(kAoGuardBandRange, s.guard_band, "(or auto)");
    if (s.resolution != 1 && s.resolution != 2 && s.resolution != 4)
        throw Error("--ao-resolution: the divisor must be 1 (full), 2 (half) or 4 (quarter), got " + std::to_string(s.resolution));
}

const char* ao_method_name(AoMethod m) {
    switch (m) {
        case AoMethod::None: return "none";
        case AoMethod::Crytek: return "crytek";
        case AoMethod::Hemisphere: return "hemisphere";
        case AoMethod::Hbao: return "hbao";
        case AoMethod::Gtao: return "gtao";
        case AoMethod::Ssdo: return "ssdo";
        case AoMethod::Raytraced: return "raytraced";
        case AoMethod::Hybrid: return "hybrid";
    }
    return "unknown";
}

// Samples -> tables. Point kernels (crytek, hemisphere, ssdo): N points, N depth reads.
// hbao: directions = floor(sqrt N), steps = floor(N / directions) (16 -> 4 x 4, 32 -> 5 x 6).
// gtao: slices = floor(sqrt(N / 2)), steps per side = round(N / (2 slices)), so N = slices x 2 x
// steps depth reads (16 -> 2 x 2 x 4; 18 -> 3 x 2 x 3 = XeGTAO High; 1 -> 1 x 2 x 1 = 2 reads).
// `taps` is the count actually made.
namespace {
// A radius the kernels can use: positive, finite, and with a normal square (see the header comment).
bool radius_usable(float r) { return positive_finite(r) && r * r >= std::numeric_limits<float>::min(); }
}  // namespace

AoFrameConstants make_ao_frame_constants(const AoSettings& settings, const View& view) {
    AoFrameConstants k;
    k.method = settings.method;
    // The tables below hold kAoSamplesRange.hi taps at most, whichever method asks. (The other
    // settings the frame checks, check_ao_settings; here a radius that is not usable, radius_usable,
    // reads no occluder, so degenerate inputs give AO 0 rather than an error mid-frame.)
    if (!kAoSamplesRange.contains(settings.samples))
        throw Error(out_of_range_message(kAoSamplesRange, std::to_string(settings.samples), "for a screen-space method"));
    const int n = settings.samples;
    k.radius = radius_usable(settings.radius) ? settings.radius : 0.f;
    auto guard = [](float bias) { return std::isfinite(bias) ? std::clamp(bias, 0.0f, 0.25f) : 0.0f; };
    if (settings.method == AoMethod::Crytek) k.depth_bias = guard(settings.crytek_depth_bias) * k.radius;
    if (settings.method == AoMethod::Hemisphere) k.height_bias = guard(settings.hemisphere_height_bias) * k.radius;
    if (settings.method == AoMethod::Ssdo) k.height_bias = guard(settings.ssdo_height_bias) * k.radius;
    if (settings.method == AoMethod::Hbao) k.angle_bias = guard(settings.hbao_angle_bias);
    k.blur_radius = std::clamp(settings.blur_radius, 0, 16);
    if (!kAoLayersRange.contains(settings.layers)) throw Error(out_of_range_message(kAoLayersRange, std::to_string(settings.layers)));
    k.layers = settings.layers;
    k.thickness = positive_finite(settings.thickness) ? settings.thickness : 0.f;
    k.skip_planar_tiles = settings.skip_planar_tiles;

    auto pad_kernel = [&](int count) {
        const int padded = (count + kLanes - 1) / kLanes * kLanes;
        k.kernel_x.assign(size_t(padded), 0.f); k.kernel_y.assign(size_t(padded), 0.f);
        k.kernel_z.assign(size_t(padded), 0.f); k.kernel_weight.assign(size_t(padded), 0.f);
        std::fill(k.kernel_weight.begin(), k.kernel_weight.begin() + count, 1.f);
    };
    for (int c = 0; c < 16; ++c) {
        float u = random01(uint32_t(c & 3), uint32_t(c >> 2), 0, kStreamNoise);
        float v = random01(uint32_t(c & 3), uint32_t(c >> 2), 1, kStreamNoise);
        if (settings.method == AoMethod::Crytek) {  // uniform unit vector to reflect about
            float z = 1.f - 2.f * u, s = std::sqrt(std::max(0.f, 1.f - z * z)), phi = 2.f * kPi * v;
            k.noise_a[c] = s * std::cos(phi); k.noise_b[c] = s * std::sin(phi); k.noise_c[c] = z;
        } else {  // rotation about the normal
            k.noise_a[c] = std::cos(2.f * kPi * u); k.noise_b[c] = std::sin(2.f * kPi * u);
        }
    }
    switch (settings.method) {
        case AoMethod::Crytek: {
            // Antipodal pairs of points uniform in the unit ball (radius cbrt(u)).
            pad_kernel(n);
            for (int i = 0; i < n; i += 2) {
                float u = random01(uint32_t(i), 0, 0, kStreamKernel), v = random01(uint32_t(i), 0, 1, kStreamKernel);
                float z = 1.f - 2.f * u, s = std::sqrt(std::max(0.f, 1.f - z * z)), phi = 2.f * kPi * v;
                float r = std::cbrt(random01(uint32_t(i), 0, 0, kStreamKernelLength));
                vec3 p(r * s * std::cos(phi), r * s * std::sin(phi), r * z);
                k.kernel_x[size_t(i)] = p.x; k.kernel_y[size_t(i)] = p.y; k.kernel_z[size_t(i)] = p.z;
                if (i + 1 < n) { k.kernel_x[size_t(i) + 1] = -p.x; k.kernel_y[size_t(i) + 1] = -p.y; k.kernel_z[size_t(i) + 1] = -p.z; }
            }
            k.taps = n;
            break;
        }
        case AoMethod::Hemisphere: {
            // LearnOpenGL ssao.cpp: (2u-1, 2v-1, w) normalised, times a random length, times
            // lerp(0.1, 1, (i/N)^2).
            pad_kernel(n);
            for (int i = 0; i < n; ++i) {
                vec3 p(2.f * random01(uint32_t(i), 0, 0, kStreamKernel) - 1.f, 2.f * random01(uint32_t(i), 0, 1, kStreamKernel) - 1.f,
                       random01(uint32_t(i), 0, 2, kStreamKernel));
                p = safe_normalize(p, vec3(0, 0, 1));
                float t = float(i) / float(n);
                float scale = 0.1f + 0.9f * t * t;
                p *= random01(uint32_t(i), 0, 0, kStreamKernelLength) * scale;
                k.kernel_x[size_t(i)] = p.x; k.kernel_y[size_t(i)] = p.y; k.kernel_z[size_t(i)] = p.z;
            }
            k.taps = n;
            break;
        }
        case AoMethod::Ssdo: {
            // Cosine-distributed directions (Malley: uniform disk lifted to the hemisphere, with
            // stratified radius), lengths lambda in [0.1, 1].
            pad_kernel(n);
            for (int i = 0; i < n; ++i) {
                float u = (float(i) + random01(uint32_t(i), 0, 0, kStreamKernel)) / float(n);
                float phi = 2.f * kPi * random01(uint32_t(i), 0, 1, kStreamKernel);
                float rr = std::sqrt(u);
                vec3 w(rr * std::cos(phi), rr * std::sin(phi), std::sqrt(std::max(0.f, 1.f - u)));
                float lambda = 0.1f + 0.9f * random01(uint32_t(i), 0, 0, kStreamKernelLength);
                k.kernel_x[size_t(i)] = lambda * w.x; k.kernel_y[size_t(i)] = lambda * w.y; k.kernel_z[size_t(i)] = lambda * w.z;
            }
            k.taps = n;
            break;
        }
        case AoMethod::Hbao:
        case AoMethod::Gtao: {
            const bool gtao = settings.method == AoMethod::Gtao;
            int dirs, steps;
            if (gtao) {
                dirs = std::max(1, int(std::floor(std::sqrt(float(n) / 2.f))));
                steps = std::max(1, int(std::lround(float(n) / float(2 * dirs))));
                k.taps = dirs * 2 * steps;
            } else {
                dirs = std::max(1, int(std::floor(std::sqrt(float(n)))));
                steps = std::max(1, n / dirs);
                k.taps = dirs * steps;
            }
            k.directions = dirs; k.steps = steps;
            k.dir_cos.resize(size_t(16 * dirs)); k.dir_sin.resize(size_t(16 * dirs));
            k.step_fraction.resize(size_t(16 * dirs * steps));
            const float span = gtao ? kPi : 2.f * kPi;  // a gtao slice covers both sides
            const float power = std::isfinite(settings.step_power) ? std::clamp(settings.step_power, 1.f, 3.f) : 1.f;
            for (int c = 0; c < 16; ++c) {
                const float rot = random01(uint32_t(c & 3), uint32_t(c >> 2), 2, kStreamNoise);
                const float jitter = random01(uint32_t(c & 3), uint32_t(c >> 2), 3, kStreamNoise);
                for (int s = 0; s < dirs; ++s) {
                    float phi = (float(s) + rot) / float(dirs) * span;
                    k.dir_cos[size_t(c * dirs + s)] = std::cos(phi);
                    k.dir_sin[size_t(c * dirs + s)] = std::sin(phi);
                    for (int j = 0; j < steps; ++j) {
                        float fr;
                        if (gtao) {  // XeGTAO: per-step noise frac(jitter + (slice + step * slices) * golden)
                            float g = jitter + float(s + j * dirs) * 0.6180339887f;
                            g -= std::floor(g);
                            fr = (float(j) + g) / float(steps);
                        } else {
                            fr = (float(j) + jitter) / float(steps);
                        }
                        fr = power == 1.f ? fr : std::pow(fr, power);
                        k.step_fraction[size_t((c * dirs + s) * steps + j)] = fr;
                    }
                }
            }
            break;
        }
        case AoMethod::None:
        case AoMethod::Raytraced:
        case AoMethod::Hybrid:  // its screen-space part is run as gtao (compute_ao_confidence, the frame)
            break;
    }
    return k;
}

// The stages. estimate_ao runs the estimator over the window grown by the blur's reach (clipped to
// the input), into input-sized planes; blur_ao blurs the window and writes it out at the window's
// size. The whole input is the window {0, 0, w, h}; a guard band of g is {g, g, w - 2g, h - 2g}.
namespace {
int round_up8(int v) { return (v + 7) / 8 * 8; }
bool covered_depth_at(const GBuffer& gb, int x, int y) {
    const float z = gb.depth.data[size_t(y) * size_t(gb.width) + size_t(x)];
    return z < gb.background_depth && z > 0.f;
}
// The blur's reach beyond the window that the estimator fills: the blur radius rounded up to the
// 8x8 blocks (so the band's tiles keep the planar rule's and the noise tile's phase).
int blur_halo(const AoFrameConstants& k) { return k.blur_radius > 0 && k.radius > 0.f ? round_up8(k.blur_radius) : 0; }
TileRect shifted(const TileRect& r, int dx, int dy) { return TileRect{r.x0 + dx, r.y0 + dy, r.x1 + dx, r.y1 + dy}; }

void require_screen_space(AoMethod m) {
    if (!is_screen_space(m))
        throw Error(std::string("compute_screen_space_ao: '") + ao_method_name(m) + "' is not a screen-space AO method");
}

// Every caller resolves depth and normals before the stages (the frame's AO passes declare them):
// a G-buffer without them, or a window outside it, is a wiring error, not an input the user could fix.
void check_stage_inputs(const AoInputs& in, const AoWindow& win) {
    OBSCURA_CHECK(in.gb != nullptr, "the AO stages read AoInputs::gb");
    const GBuffer& gb = *in.gb;
    const size_t count = size_t(std::max(gb.width, 0)) * size_t(std::max(gb.height, 0));
    OBSCURA_CHECK(gb.width > 0 && gb.height > 0 && gb.depth.data.size() == count && gb.normal[0].data.size() == count &&
                      gb.normal[1].data.size() == count && gb.normal[2].data.size() == count,
                  "the AO stages need depth and normal planes of the G-buffer's size");
    OBSCURA_CHECK(win.width > 0 && win.height > 0 && win.x0 >= 0 && win.y0 >= 0 && win.x0 + win.width <= gb.width &&
                      win.y0 + win.height <= gb.height,
                  "the AO window lies inside the input");
}

// A tile the estimator skipped or found empty: O = 0; ssdo's direct term is albedo L_a where the
// tile is planar and covered (as ssdo_batch computes it for O = 0), its indirect term 0.
void write_unoccluded_tile(const AoPassInputs& pass, const GBuffer& gb, const TileRect& r, bool planar, AoEstimate& est) {
    const size_t w = size_t(gb.width);
    const bool is_ssdo = pass.k->method == AoMethod::Ssdo;
    for (int y = r.y0; y < r.y1; ++y) {
        float* raw = est.raw.data.data() + size_t(y) * w;
        std::fill(raw + r.x0, raw + r.x1, 0.f);
        if (!is_ssdo) continue;
        for (int x = r.x0; x < r.x1; ++x) {
            const size_t i = size_t(y) * w + size_t(x);
            for (int c = 0; c < 3; ++c) {
                float dv = 0.f;
                if (planar && gb.covered(i)) {
                    dv = (pass.albedo[c] ? pass.albedo[c][i] : 1.f) * pass.ambient[c] * (1.f - 0.f);
                    dv = std::isfinite(dv) ? dv : 0.f;
                }
                est.direct[c].data[i] = dv;
                est.indirect[c].data[i] = 0.f;
            }
        }
    }
}

void estimate_tile(const AoPassInputs& pass, const TileRect& r, AoEstimate& est) {
    float* const raw = est.raw.data.data();
    float* dir[3] = {};
    float* ind[3] = {};
    for (int c = 0; c < 3 && pass.k->method == AoMethod::Ssdo; ++c) {
        dir[c] = est.direct[c].data.data();
        ind[c] = est.indirect[c].data.data();
    }
    switch (pass.k->method) {
        case AoMethod::Crytek: crytek_tile(pass, r, raw); break;
        case AoMethod::Hemisphere: hemisphere_tile(pass, r, raw); break;
        case AoMethod::Hbao: hbao_tile(pass, r, raw); break;
        case AoMethod::Gtao: gtao_tile(pass, r, raw); break;
        case AoMethod::Ssdo: ssdo_tile(pass, r, raw, dir, ind); break;
        case AoMethod::None:
        case AoMethod::Raytraced:
        case AoMethod::Hybrid: break;  // rejected by estimate_ao
    }
}
}  // namespace

AoWindow AoWindow::whole(const GBuffer& gb) { return {0, 0, gb.width, gb.height}; }
AoWindow AoWindow::inside_band(const GBuffer& extended, int g) { return {g, g, extended.width - 2 * g, extended.height - 2 * g}; }

void estimate_ao(const AoFrameConstants& k, const View& view, const AoInputs& in, AoWindow win, AoEstimate& est) {
    Stopwatch clock;
    require_screen_space(k.method);
    check_stage_inputs(in, win);
    const GBuffer& gb = *in.gb;
    const int we = gb.width, he = gb.height;
    const bool is_ssdo = k.method == AoMethod::Ssdo;
    ensure(est.raw, we, he);
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) { ensure(est.direct[c], we, he); ensure(est.indirect[c], we, he); }
        else { est.direct[c] = Plane<float>(); est.indirect[c] = Plane<float>(); }
    }
    const AoPassInputs pass = make_pass_inputs(k, view, gb, in);
    // The region: the window grown by the blur's reach, so the blur near the window's edge reads
    // estimated values beyond it (a guard band holds them; the whole input clips it to itself).
    const int halo = blur_halo(k);
    const int ex0 = std::max(0, win.x0 - halo), ey0 = std::max(0, win.y0 - halo);
    const int ex1 = std::min(we, win.x0 + win.width + halo), ey1 = std::min(he, win.y0 + win.height + halo);
    const TileGrid grid(ex1 - ex0, ey1 - ey0);
    est.tile_state.assign(size_t(grid.count()), 0);  // 0 no covered pixel, 1 estimated, 2 planar (skipped)
    est.tile_pixels.assign(size_t(grid.count()), 0);  // covered pixels inside the window
    const bool planar_rule = k.skip_planar_tiles && k.method != AoMethod::Crytek && k.radius > 0.f;
    const int bw = (we + kBlock - 1) / kBlock, bh = (he + kBlock - 1) / kBlock;
    if (planar_rule) {  // every block of the input: the rule's footprint may reach beyond the region
        est.blocks.resize(size_t(bw) * size_t(bh) * kBlockFloats);
        summarize_all_blocks(pass, we, he, bw, bh, est.blocks.data());
    }
    parallel_for_tiles(grid, [&](const TileRect& r0, int tile) {
        const TileRect r = shifted(r0, ex0, ey0);
        uint64_t pixels = 0, inner = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                const bool c = covered_depth_at(gb, x, y);
                pixels += c ? 1 : 0;
                inner += c && x >= win.x0 && x < win.x0 + win.width && y >= win.y0 && y < win.y0 + win.height ? 1 : 0;
            }
        est.tile_pixels[size_t(tile)] = inner;
        const bool planar = pixels > 0 && planar_rule && planar_tile(pass, r, bw, bh, est.blocks.data());
        est.tile_state[size_t(tile)] = pixels == 0 ? 0 : planar ? 2 : 1;
        if (pixels > 0 && k.radius > 0.f && !planar)
            estimate_tile(pass, r, est);
        else
            write_unoccluded_tile(pass, gb, r, planar, est);
    });
    sum_tile_stats(est.tile_state.data(), est.tile_pixels.data(), grid.count(), k.taps, est.stats);
    est.stats.ms = clock.ms();
}

void blur_ao(const AoFrameConstants& k, const View& view, const AoInputs& in, AoEstimate& est, AoWindow win, AoOutput& out) {
    check_stage_inputs(in, win);
    const GBuffer& gb = *in.gb;
    const int we = gb.width, he = gb.height, w = win.width, h = win.height;
    const bool is_ssdo = k.method == AoMethod::Ssdo;
    const bool blur = k.blur_radius > 0 && k.radius > 0.f;
    OBSCURA_CHECK(est.raw.width == we && est.raw.height == he && (!is_ssdo || est.direct[0].width == we),
                  "blur_ao reads estimate_ao's planes of the same input");
    // The blur writes input-sized planes: the outputs themselves for the whole input, else scratch
    // whose window is copied out. Without a blur the estimate is copied out as it is.
    const bool whole = win.x0 == 0 && win.y0 == 0 && w == we && h == he;
    ensure(out.ao, w, h);
    if (!whole) ensure(out.ao_raw, w, h);  // whole: AO.raw is the estimate's plane (below)
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) { ensure(out.ssdo_direct[c], w, h); ensure(out.ssdo_indirect[c], w, h); }
        else { out.ssdo_direct[c] = Plane<float>(); out.ssdo_indirect[c] = Plane<float>(); }
    }
    const int planes = is_ssdo ? 7 : 1;
    const float* src[7] = {est.raw.data.data()};
    float* outp[7] = {out.ao.data.data()};
    for (int c = 0; c < 3 && is_ssdo; ++c) {
        src[1 + c] = est.direct[c].data.data(); src[4 + c] = est.indirect[c].data.data();
        outp[1 + c] = out.ssdo_direct[c].data.data(); outp[4 + c] = out.ssdo_indirect[c].data.data();
    }
    float* dst[7] = {};
    for (int p = 0; p < planes; ++p) {
        if (!blur) { dst[p] = const_cast<float*>(src[p]); continue; }  // read only: copied out below
        if (whole) { dst[p] = outp[p]; continue; }
        ensure(out.scratch_blurred[p], we, he);
        dst[p] = out.scratch_blurred[p].data.data();
    }
    const AoPassInputs pass = make_pass_inputs(k, view, gb, in);
    const int halo = blur_halo(k);
    parallel_for_tiles(TileGrid(w, h), [&](const TileRect& r0, int) {
        const TileRect r = shifted(r0, win.x0, win.y0);
        bool any_covered = false;
        for (int y = r.y0; y < r.y1 && !any_covered; ++y)
            for (int x = r.x0; x < r.x1 && !any_covered; ++x) any_covered = covered_depth_at(gb, x, y);
        // Every raw value the blur reads is 0 (planar or open tiles): it would write exactly 0, so it
        // is skipped, as the estimator skips planar tiles. SSDO's colour terms still need it.
        bool raw_zero = !is_ssdo;
        const int ry0 = std::max(0, r.y0 - halo), ry1 = std::min(he, r.y1 + halo);
        const int rx0 = std::max(0, r.x0 - halo), rx1 = std::min(we, r.x1 + halo);
        for (int y = ry0; y < ry1 && raw_zero; ++y)
            for (int x = rx0; x < rx1 && raw_zero; ++x) raw_zero = src[0][size_t(y) * size_t(we) + size_t(x)] == 0.f;
        const bool run = blur && any_covered && !raw_zero;
        if (run) blur_tile(pass, r, src, dst, planes);
        for (int y = r0.y0; y < r0.y1; ++y) {
            const size_t e = size_t(y + win.y0) * size_t(we) + size_t(r.x0), i = size_t(y) * size_t(w) + size_t(r0.x0);
            const size_t n = size_t(r0.x1 - r0.x0);
            if (!whole) std::copy(src[0] + e, src[0] + e + n, out.ao_raw.data.data() + i);
            for (int p = 0; p < planes; ++p) {
                if (!run && blur) std::fill(outp[p] + i, outp[p] + i + n, 0.f);  // empty, or every raw value 0
                else if (dst[p] != outp[p]) std::copy(dst[p] + e, dst[p] + e + n, outp[p] + i);
            }
        }
    });
    // The whole input: AO.raw is the estimate itself, so the planes trade places instead of being
    // copied (a cold frame then touches one plane fewer). estimate_and_blur_ao traded them before
    // the estimate, so AO.raw keeps its one plane from frame to frame.
    if (whole) std::swap(out.ao_raw, est.raw);
}

void estimate_and_blur_ao(const AoFrameConstants& k, const View& view, const AoInputs& in, AoWindow win, AoOutput& out) {
    const bool whole = in.gb && win.x0 == 0 && win.y0 == 0 && win.width == in.gb->width && win.height == in.gb->height;
    if (whole) std::swap(out.ao_raw, out.estimate.raw);  // the estimate is written into AO.raw's own plane
    estimate_ao(k, view, in, win, out.estimate);
    blur_ao(k, view, in, out.estimate, win, out);
}

void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const AoInputs& inputs,
                             AoOutput& out, AoStats& stats, int guard_band) {
    Stopwatch clock;
    require_screen_space(settings.method);
    OBSCURA_CHECK(inputs.gb == nullptr || inputs.gb == &gb, "compute_screen_space_ao reads its gb");
    OBSCURA_CHECK(guard_band == 0 || (guard_band == ao_guard_band_pixels(guard_band, settings) && gb.width > 2 * guard_band &&
                                      gb.height > 2 * guard_band),
                  "the banded AO pass needs the extended G-buffer and a band from ao_guard_band_pixels");
    AoInputs in = inputs;
    in.gb = &gb;
    const AoWindow window = guard_band == 0 ? AoWindow::whole(gb) : AoWindow::inside_band(gb, guard_band);
    check_stage_inputs(in, window);
    const AoFrameConstants k = make_ao_frame_constants(settings, view);
    estimate_and_blur_ao(k, view, in, window, out);
    stats = out.estimate.stats;
    stats.ms = clock.ms();
}

// The guard band: the stages above over the window inside it.
int ao_guard_band_pixels(int requested, const AoSettings& settings) {
    if (requested <= 0) return 0;
    const int blur = std::clamp(settings.blur_radius, 0, 16);
    return std::min(kAoGuardBandMax, std::max(round_up8(requested), round_up8(blur)));
}

int ao_guard_band_auto(const AoSettings& settings, const View& view, const Plane<float>& depth, float background_depth) {
    const AoMethod m = settings.method;
    if (!is_screen_space(m) || !radius_usable(settings.radius)) return 0;
    AoPassInputs pass;
    pass.pixel_scale = view.pixels_per_unit(1.0f);
    pass.max_screen_radius = float(view.width + view.height);
    const bool horizon = is_horizon_method(m);
    const float stretch = horizon ? 1.f : std::sqrt(1.f + std::max(view.tan_half_x * view.tan_half_x, view.tan_half_y * view.tan_half_y));
    const int w = depth.width, h = depth.height;
    float reach = 0.f;  // a maximum: the same for any order
    for (int y = 0; y < h; ++y) {
        const float* z = depth.row(y);
        for (int x = 0; x < w; ++x) {
            if (!(z[x] < background_depth && z[x] > 0.f)) continue;
            const float edge = float(std::min(std::min(x, w - 1 - x), std::min(y, h - 1 - y))) + 0.5f;
            reach = std::max(reach, screen_radius(pass, z[x], settings.radius) * stretch - edge);
        }
    }
    return reach > 0.f ? int(std::min(std::ceil(reach), float(kAoGuardBandMax))) : 0;
}

}  // namespace obscura
