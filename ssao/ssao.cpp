// Screen-space ambient occlusion: five estimators of the occluded fraction O over the G-buffer.
//
// Layout of the work. compute_screen_space_ao (this file) builds the per-frame constants once
// (make_ao_frame_constants: sample tables and the 4x4 noise tile), then runs two tile-parallel
// passes: the estimator (ao_raw, and for SSDO its colour planes) and a separable depth-aware blur
// (ao). The estimators are in point_estimators.cpp (crytek, hemisphere, ssdo) and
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

void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const SsdoInputs& ssdo,
                             AoOutput& out, AoStats& stats) {
    Stopwatch clock;
    if (!is_screen_space(settings.method))
        throw Error(std::string("compute_screen_space_ao: '") + ao_method_name(settings.method) + "' is not a screen-space AO method");
    const int w = gb.width, h = gb.height;
    const size_t count = size_t(std::max(w, 0)) * size_t(std::max(h, 0));
    // Every caller resolves depth and normals before this pass (the frame's AO pass declares them):
    // a G-buffer without them is a wiring error, not an input the user could fix.
    OBSCURA_CHECK(w > 0 && h > 0 && gb.depth.data.size() == count && gb.normal[0].data.size() == count &&
                      gb.normal[1].data.size() == count && gb.normal[2].data.size() == count,
                  "compute_screen_space_ao needs depth and normal planes of the G-buffer's size");
    AoFrameConstants k = make_ao_frame_constants(settings, view);
    if (!(ssdo.depth2 && ssdo.depth2->data.size() == count)) k.layers = 1;  // no second layer to read
    const bool is_ssdo = settings.method == AoMethod::Ssdo;
    const bool blur = k.blur_radius > 0 && k.radius > 0.f;
    ensure(out.ao, w, h);
    ensure(out.ao_raw, w, h);
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) { ensure(out.ssdo_direct[c], w, h); ensure(out.ssdo_indirect[c], w, h); }
        else { out.ssdo_direct[c] = Plane<float>(); out.ssdo_indirect[c] = Plane<float>(); }
    }
    for (int c = 0; c < 6; ++c) {
        if (is_ssdo && blur) ensure(out.scratch_ssdo[c], w, h);
        else out.scratch_ssdo[c] = Plane<float>();
    }
    // SSDO's colour terms: straight into the outputs without a blur, else into scratch planes that
    // the blur reads (it cannot run in place: a tile's blur reads its neighbours' pixels).
    float* col_dir[3] = {};
    float* col_ind[3] = {};
    if (is_ssdo)
        for (int c = 0; c < 3; ++c) {
            col_dir[c] = (blur ? out.scratch_ssdo[2 * c] : out.ssdo_direct[c]).data.data();
            col_ind[c] = (blur ? out.scratch_ssdo[2 * c + 1] : out.ssdo_indirect[c]).data.data();
        }
    const AoPassInputs pass = make_pass_inputs(k, view, gb, ssdo);
    const TileGrid grid(w, h);
    out.scratch_tiles.assign(size_t(grid.count()), 0);
    out.scratch_pixels.assign(size_t(grid.count()), 0);
    uint8_t* const tile_state = out.scratch_tiles.data();  // 0 no covered pixel, 1 estimated, 2 planar (skipped)
    uint64_t* const tile_pixels = out.scratch_pixels.data();

    // Block summaries for the planar-tile rule.
    const bool planar_rule = settings.skip_planar_tiles && settings.method != AoMethod::Crytek && k.radius > 0.f;
    const int bw = (w + kBlock - 1) / kBlock, bh = (h + kBlock - 1) / kBlock;
    if (planar_rule) {
        out.scratch_blocks.resize(size_t(bw) * size_t(bh) * kBlockFloats);
        float* blocks = out.scratch_blocks.data();
        summarize_all_blocks(pass, w, h, bw, bh, blocks);
    }

    // Pass 1: the estimator.
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        uint64_t pixels = 0;
        for (int y = r.y0; y < r.y1; ++y) {
            const float* z = gb.depth.row(y);
            for (int x = r.x0; x < r.x1; ++x) pixels += z[x] < gb.background_depth && z[x] > 0.f ? 1 : 0;
        }
        tile_pixels[tile] = pixels;
        const bool planar = pixels > 0 && planar_rule && planar_tile(pass, r, bw, bh, out.scratch_blocks.data());
        tile_state[tile] = pixels == 0 ? 0 : planar ? 2 : 1;
        const bool run = pixels > 0 && k.radius > 0.f && !planar;
        if (run) {
            float* const raw = out.ao_raw.data.data();
            switch (settings.method) {
                case AoMethod::Crytek: crytek_tile(pass, r, raw); break;
                case AoMethod::Hemisphere: hemisphere_tile(pass, r, raw); break;
                case AoMethod::Hbao: hbao_tile(pass, r, raw); break;
                case AoMethod::Gtao: gtao_tile(pass, r, raw); break;
                case AoMethod::Ssdo: ssdo_tile(pass, r, raw, col_dir, col_ind); break;
                case AoMethod::None:
                case AoMethod::Raytraced:
                case AoMethod::Hybrid: break;  // rejected above
            }
            return;
        }
        for (int y = r.y0; y < r.y1; ++y) {
            float* raw = out.ao_raw.row(y);
            std::fill(raw + r.x0, raw + r.x1, 0.f);
            if (!is_ssdo) continue;
            for (int x = r.x0; x < r.x1; ++x) {
                const int i = y * w + x;
                for (int c = 0; c < 3; ++c) {
                    // Planar: O = 0, so the direct term is albedo L_a (as ssdo_batch computes it).
                    float dv = 0.f;
                    if (planar && gb.covered(size_t(i))) {
                        float alb = pass.albedo[c] ? pass.albedo[c][i] : 1.f;
                        dv = alb * pass.ambient[c] * (1.f - 0.f);
                        dv = std::isfinite(dv) ? dv : 0.f;
                    }
                    col_dir[c][i] = dv;
                    col_ind[c][i] = 0.f;
                }
            }
        }
    });

    // Pass 2: the blur, ao_raw (and the SSDO planes) -> ao, fused per tile.
    if (!blur) {
        out.ao.data = out.ao_raw.data;
    } else {
        const int planes = is_ssdo ? 7 : 1;
        const float* src[7];
        float* dst[7];
        src[0] = out.ao_raw.data.data();
        dst[0] = out.ao.data.data();
        for (int c = 0; c < 3 && is_ssdo; ++c) {
            src[1 + c] = col_dir[c]; dst[1 + c] = out.ssdo_direct[c].data.data();
            src[4 + c] = col_ind[c]; dst[4 + c] = out.ssdo_indirect[c].data.data();
        }
        parallel_for_tiles(grid, [&](const TileRect& rect, int tile) {
            // Empty tiles: every output 0. Planar tiles: every raw value the blur would read is 0
            // (the rule covers the blur halo), so O is 0; SSDO's colour terms still need the blur.
            const int zero_planes = tile_state[tile] == 0 ? planes : (tile_state[tile] == 2 && !is_ssdo) ? 1 : 0;
            if (zero_planes > 0) {
                for (int y = rect.y0; y < rect.y1; ++y)
                    for (int c = 0; c < zero_planes; ++c) std::fill(dst[c] + y * w + rect.x0, dst[c] + y * w + rect.x1, 0.f);
                return;
            }
            blur_tile(pass, rect, src, dst, planes);
        });
    }

    sum_tile_stats(tile_state, tile_pixels, grid.count(), k.taps, stats);
    stats.ms = clock.ms();
}

// The guard band. The no-band pass above is left as it is, so its bits cannot move; this one
// differs only in where it reads and writes: the estimator over region E (the output window grown
// by the blur's reach, in extended coordinates) into extended scratch planes, the blur over the
// window, and the window copied out at the output's size.
namespace {
int round_up8(int v) { return (v + 7) / 8 * 8; }
}  // namespace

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

void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const SsdoInputs& ssdo,
                             AoOutput& out, AoStats& stats, int guard_band) {
    if (guard_band == 0) {
        compute_screen_space_ao(settings, view, gb, ssdo, out, stats);
        return;
    }
    Stopwatch clock;
    if (!is_screen_space(settings.method))
        throw Error(std::string("compute_screen_space_ao: '") + ao_method_name(settings.method) + "' is not a screen-space AO method");
    const int g = guard_band, we = gb.width, he = gb.height, w = we - 2 * g, h = he - 2 * g;
    const size_t count = size_t(std::max(we, 0)) * size_t(std::max(he, 0));
    OBSCURA_CHECK(g == ao_guard_band_pixels(g, settings) && w > 0 && h > 0 && gb.depth.data.size() == count &&
                      gb.normal[0].data.size() == count && gb.normal[1].data.size() == count && gb.normal[2].data.size() == count,
                  "the banded AO pass needs depth and normal planes of the extended G-buffer and a band from ao_guard_band_pixels");
    const AoFrameConstants k = make_ao_frame_constants(settings, view);
    const bool is_ssdo = settings.method == AoMethod::Ssdo;
    const bool blur = k.blur_radius > 0 && k.radius > 0.f;
    ensure(out.ao, w, h);
    ensure(out.ao_raw, w, h);
    Plane<float>* sb = out.scratch_band;
    ensure(sb[0], we, he);
    if (blur) ensure(sb[1], we, he); else sb[1] = Plane<float>();
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) { ensure(out.ssdo_direct[c], w, h); ensure(out.ssdo_indirect[c], w, h); }
        else { out.ssdo_direct[c] = Plane<float>(); out.ssdo_indirect[c] = Plane<float>(); }
        for (int p : {2 + 2 * c, 3 + 2 * c}) {
            if (is_ssdo) ensure(sb[p], we, he); else sb[p] = Plane<float>();
        }
        for (int p : {8 + c, 11 + c}) {
            if (is_ssdo && blur) ensure(sb[p], we, he); else sb[p] = Plane<float>();
        }
    }
    float* const raw = sb[0].data.data();
    float* col_dir[3] = {};
    float* col_ind[3] = {};
    if (is_ssdo)
        for (int c = 0; c < 3; ++c) { col_dir[c] = sb[2 + 2 * c].data.data(); col_ind[c] = sb[3 + 2 * c].data.data(); }
    const AoPassInputs pass = make_pass_inputs(k, view, gb, ssdo);

    // E: the window grown by the blur's reach (g >= it, by ao_guard_band_pixels).
    const int halo = blur ? round_up8(k.blur_radius) : 0, o = g - halo;
    const TileGrid grid(w + 2 * halo, h + 2 * halo);
    auto shift = [](const TileRect& r, int by) { return TileRect{r.x0 + by, r.y0 + by, r.x1 + by, r.y1 + by}; };
    out.scratch_tiles.assign(size_t(grid.count()), 0);
    out.scratch_pixels.assign(size_t(grid.count()), 0);
    uint8_t* const tile_state = out.scratch_tiles.data();
    uint64_t* const tile_pixels = out.scratch_pixels.data();  // covered pixels inside the window
    const bool planar_rule = settings.skip_planar_tiles && settings.method != AoMethod::Crytek && k.radius > 0.f;
    const int bw = (we + kBlock - 1) / kBlock, bh = (he + kBlock - 1) / kBlock;
    if (planar_rule) {  // every block of the extended image: the rule's footprint may reach into the band
        out.scratch_blocks.resize(size_t(bw) * size_t(bh) * kBlockFloats);
        float* blocks = out.scratch_blocks.data();
        summarize_all_blocks(pass, we, he, bw, bh, blocks);
    }
    auto covered = [&](int x, int y) { const float z = gb.depth.data[size_t(y) * size_t(we) + size_t(x)]; return z < gb.background_depth && z > 0.f; };
    parallel_for_tiles(grid, [&](const TileRect& r0, int tile) {
        const TileRect r = shift(r0, o);
        uint64_t pixels = 0, inner = 0;
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                const bool c = covered(x, y);
                pixels += c ? 1 : 0;
                inner += c && x >= g && x < g + w && y >= g && y < g + h ? 1 : 0;
            }
        tile_pixels[tile] = inner;
        const bool planar = pixels > 0 && planar_rule && planar_tile(pass, r, bw, bh, out.scratch_blocks.data());
        tile_state[tile] = pixels == 0 ? 0 : planar ? 2 : 1;
        if (pixels > 0 && k.radius > 0.f && !planar) {
            switch (settings.method) {
                case AoMethod::Crytek: crytek_tile(pass, r, raw); break;
                case AoMethod::Hemisphere: hemisphere_tile(pass, r, raw); break;
                case AoMethod::Hbao: hbao_tile(pass, r, raw); break;
                case AoMethod::Gtao: gtao_tile(pass, r, raw); break;
                case AoMethod::Ssdo: ssdo_tile(pass, r, raw, col_dir, col_ind); break;
                case AoMethod::None:
                case AoMethod::Raytraced:
                case AoMethod::Hybrid: break;  // rejected above
            }
            return;
        }
        for (int y = r.y0; y < r.y1; ++y) {
            std::fill(raw + size_t(y) * size_t(we) + size_t(r.x0), raw + size_t(y) * size_t(we) + size_t(r.x1), 0.f);
            if (!is_ssdo) continue;
            for (int x = r.x0; x < r.x1; ++x) {
                const int i = y * we + x;
                for (int c = 0; c < 3; ++c) {  // as the no-band pass: planar O = 0, direct term albedo L_a
                    float dv = 0.f;
                    if (planar && gb.covered(size_t(i))) {
                        dv = (pass.albedo[c] ? pass.albedo[c][i] : 1.f) * pass.ambient[c] * (1.f - 0.f);
                        dv = std::isfinite(dv) ? dv : 0.f;
                    }
                    col_dir[c][i] = dv;
                    col_ind[c][i] = 0.f;
                }
            }
        }
    });

    // The window: blurred (or not), then copied out at the output's size.
    const int planes = is_ssdo ? 7 : 1;
    const float* src[7] = {raw};
    float* dst[7] = {blur ? sb[1].data.data() : raw};
    float* outp[7] = {out.ao.data.data()};
    for (int c = 0; c < 3 && is_ssdo; ++c) {
        src[1 + c] = col_dir[c]; src[4 + c] = col_ind[c];
        dst[1 + c] = blur ? sb[8 + c].data.data() : col_dir[c];
        dst[4 + c] = blur ? sb[11 + c].data.data() : col_ind[c];
        outp[1 + c] = out.ssdo_direct[c].data.data(); outp[4 + c] = out.ssdo_indirect[c].data.data();
    }
    parallel_for_tiles(TileGrid(w, h), [&](const TileRect& r0, int) {
        const TileRect r = shift(r0, g);
        bool any_covered = false;
        for (int y = r.y0; y < r.y1 && !any_covered; ++y)
            for (int x = r.x0; x < r.x1 && !any_covered; ++x) any_covered = covered(x, y);
        // Every raw value the blur reads is 0 (planar or open tiles): it would write exactly 0, so
        // it is skipped, as the no-band pass skips planar tiles. SSDO's colour terms still need it.
        bool raw_zero = !is_ssdo;
        for (int y = r.y0 - halo; y < r.y1 + halo && raw_zero; ++y)
            for (int x = r.x0 - halo; x < r.x1 + halo && raw_zero; ++x) raw_zero = raw[size_t(y) * size_t(we) + size_t(x)] == 0.f;
        if (blur && any_covered && !raw_zero) blur_tile(pass, r, src, dst, planes);
        for (int y = r0.y0; y < r0.y1; ++y) {
            const size_t e = size_t(y + g) * size_t(we) + size_t(r.x0), i = size_t(y) * size_t(w) + size_t(r0.x0);
            const size_t n = size_t(r0.x1 - r0.x0);
            std::copy(raw + e, raw + e + n, out.ao_raw.data.data() + i);
            for (int p = 0; p < planes; ++p) {
                if ((any_covered && !raw_zero) || !blur) std::copy(dst[p] + e, dst[p] + e + n, outp[p] + i);
                else std::fill(outp[p] + i, outp[p] + i + n, 0.f);  // empty, or every raw value 0
            }
        }
    });

    sum_tile_stats(tile_state, tile_pixels, grid.count(), k.taps, stats);
    stats.ms = clock.ms();
}
}  // namespace obscura
