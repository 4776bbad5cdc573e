#include "gbuffer/compact.h"

#include <array>
#include <cmath>
#include <limits>

#include "core/encoding.h"
#include "core/error.h"
#include "core/parallel.h"

namespace obscura {
GBufferFormat parse_gbuffer_format(const std::string& name) {
    if (name == "full") return GBufferFormat::Full;
    if (name == "compact") return GBufferFormat::Compact;
    throw Error("--gbuffer-format: unknown format '" + name + "' (valid: full, compact)");
}
const char* gbuffer_format_name(GBufferFormat f) { return f == GBufferFormat::Compact ? "compact" : "full"; }

namespace compact {
namespace {
using simd::f8;
using simd::i8;

struct Tables {
    std::array<float, 255> threshold;  // srgb8_threshold
    std::array<float, 256> srgb;       // code -> linear
    std::array<float, 256> shininess;  // code -> alpha
    Tables() {
        for (int k = 0; k < 255; ++k) {
            // Code k + 1 begins where the encode's exact value crosses k + 0.5 (round half up).
            const double b = srgb_decode((k + 0.5) / 255.0);
            float t = float(b);
            if (double(t) < b) t = std::nextafter(t, 2.0f);
            threshold[size_t(k)] = t;
        }
        for (int c = 0; c < 256; ++c) srgb[size_t(c)] = float(srgb_decode(c / 255.0));
        shininess[0] = 0.0f;
        for (int c = 1; c < 256; ++c) shininess[size_t(c)] = float(std::pow(kShininessMax, double(c - 1) / kShininessCodes));
    }
};
const Tables& tables() {
    static const Tables t;
    return t;
}

float sign_not_zero(float v) { return v >= 0.0f ? 1.0f : -1.0f; }
f8 sign_not_zero(f8 v) { return simd::select(v >= 0.0f, simd::splat(1.0f), simd::splat(-1.0f)); }
f8 abs8(f8 v) { return simd::bit_and(v, (f8)simd::splat_i(0x7fffffff)); }

// Decode multiplies (one division per pixel, for the normalise, instead of five): the shade loop
// decodes every covered pixel. Deterministic all the same; the round trip's bound allows the ulps.
constexpr float kOctInverse = 1.0f / kOctScale;

// Round to nearest, ties to even (the default rounding mode): what vcvtps2dq does in the lanes.
int32_t snorm16(float v) {
    v = v < -1.0f ? -1.0f : (1.0f < v ? 1.0f : v);
    return int32_t(std::nearbyint(v * kOctScale));
}
uint32_t pack_oct(int32_t x, int32_t y) { return (uint32_t(x) & 0xffffu) | (uint32_t(y) << 16); }
}  // namespace

float srgb8_threshold(int k) { return tables().threshold[size_t(k)]; }

uint32_t encode_oct(vec3 n) {
    const float l1 = std::fabs(n.x) + std::fabs(n.y) + std::fabs(n.z);
    if (!(l1 > 0.0f) || !std::isfinite(l1)) return kOctZero;
    const float inv = 1.0f / l1;  // one division for both coordinates (the resolve encodes every pixel)
    float x = n.x * inv, y = n.y * inv;
    if (n.z < 0.0f) {  // the lower hemisphere folds over the diamond's edges (survey, listing 1)
        const float fx = (1.0f - std::fabs(y)) * sign_not_zero(x), fy = (1.0f - std::fabs(x)) * sign_not_zero(y);
        x = fx;
        y = fy;
    }
    return pack_oct(snorm16(x), snorm16(y));
}

vec3 decode_oct(uint32_t code) {
    if (code == kOctZero) return vec3(0.0f);
    float x = float(int16_t(code & 0xffffu)) * kOctInverse, y = float(int16_t(code >> 16)) * kOctInverse;
    x = x < -1.0f ? -1.0f : x;
    y = y < -1.0f ? -1.0f : y;
    const float z = 1.0f - std::fabs(x) - std::fabs(y);
    if (z < 0.0f) {
        const float fx = (1.0f - std::fabs(y)) * sign_not_zero(x), fy = (1.0f - std::fabs(x)) * sign_not_zero(y);
        x = fx;
        y = fy;
    }
    const float inv = 1.0f / std::sqrt(x * x + y * y + z * z);
    return vec3(x * inv, y * inv, z * inv);
}

uint32_t encode_srgb8(float linear) {
    // Binary search of the 255 boundaries (NaN compares false everywhere: code 0).
    const auto& t = tables().threshold;
    uint32_t lo = 0, hi = 255;  // the answer is in [lo, hi]
    while (lo < hi) {
        const uint32_t mid = (lo + hi) / 2;  // is code > mid, i.e. linear >= threshold[mid]?
        if (linear >= t[mid]) lo = mid + 1; else hi = mid;
    }
    return lo;
}
float decode_srgb8(uint32_t code) { return tables().srgb[code & 0xffu]; }
uint32_t encode_rgb8(vec3 c) { return encode_srgb8(c.x) | (encode_srgb8(c.y) << 8) | (encode_srgb8(c.z) << 16); }
vec3 decode_rgb8(uint32_t w) { return vec3(decode_srgb8(w), decode_srgb8(w >> 8), decode_srgb8(w >> 16)); }

uint32_t encode_shininess8(float alpha) {
    // As shading reads alpha (shading.cpp: not finite -> 1, then clamped to [1, 10000]), except
    // that 0 and below keep code 0, which shading reads as 1 as well.
    if (!std::isfinite(alpha)) return 1;
    if (!(alpha > 0.0f)) return 0;
    const double a = std::fmin(std::fmax(double(alpha), 1.0), kShininessMax);
    // Nearest in log space: the relative error is what a specular exponent's error costs.
    const long c = std::lround(kShininessCodes * std::log(a) / std::log(kShininessMax));
    return uint32_t(1 + c);
}
float decode_shininess8(uint32_t code) { return tables().shininess[code & 0xffu]; }

i8 encode_oct_lanes(const f8 n[3]) {
    const f8 l1 = abs8(n[0]) + abs8(n[1]) + abs8(n[2]);
    const i8 ok = (l1 > 0.0f) & (l1 < std::numeric_limits<float>::infinity());
    const f8 inv = 1.0f / l1;
    f8 x = n[0] * inv, y = n[1] * inv;
    const f8 fx = (1.0f - abs8(y)) * sign_not_zero(x), fy = (1.0f - abs8(x)) * sign_not_zero(y);
    const i8 lower = n[2] < 0.0f;
    x = simd::select(lower, fx, x);
    y = simd::select(lower, fy, y);
    auto q = [](f8 v) {
        v = simd::select(v < -1.0f, simd::splat(-1.0f), simd::select(simd::splat(1.0f) < v, simd::splat(1.0f), v));
        return simd::round_to_int(v * kOctScale);
    };
    const i8 code = (q(x) & 0xffff) | (q(y) << 16);
    return simd::select(ok, code, simd::splat_i(int32_t(kOctZero)));
}

void decode_oct_lanes(i8 code, f8 n[3]) {
    const i8 zero = code == simd::splat_i(int32_t(kOctZero));
    f8 x = simd::to_float((code << 16) >> 16) * kOctInverse, y = simd::to_float(code >> 16) * kOctInverse;
    x = simd::select(x < -1.0f, simd::splat(-1.0f), x);
    y = simd::select(y < -1.0f, simd::splat(-1.0f), y);
    const f8 z = 1.0f - abs8(x) - abs8(y);
    const f8 fx = (1.0f - abs8(y)) * sign_not_zero(x), fy = (1.0f - abs8(x)) * sign_not_zero(y);
    const i8 lower = z < 0.0f;
    x = simd::select(lower, fx, x);
    y = simd::select(lower, fy, y);
    const f8 inv = 1.0f / simd::sqrt(x * x + y * y + z * z);
    const f8 v[3] = {x * inv, y * inv, z * inv};
    for (int k = 0; k < 3; ++k) n[k] = simd::select(zero, simd::splat(0.0f), v[k]);
}

void decode_rgb8_lanes(i8 w, f8 rgb[3]) {
    const float* t = tables().srgb.data();
    const i8 all = simd::splat_i(-1);
    for (int k = 0; k < 3; ++k) rgb[k] = simd::gather_masked(t, (w >> (8 * k)) & 0xff, all, 0.0f);
}
f8 decode_shininess8_lanes(i8 w) {
    return simd::gather_masked(tables().shininess.data(), (w >> 24) & 0xff, simd::splat_i(-1), 0.0f);
}

// Rows in parallel (each pixel a pure function of its word, so any partition gives the same planes).
template <class Row>
void rows(const Plane<uint32_t>& in, Row row) {
    parallel_for_each_index(in.height, [&](int y) { row(size_t(y) * size_t(in.width), size_t(in.width)); });
}
void decode_oct_plane(const Plane<uint32_t>& in, Plane<float> out[3]) {
    for (int k = 0; k < 3; ++k) out[k].resize(in.width, in.height);
    rows(in, [&](size_t i0, size_t n) {
        size_t x = 0;
        for (; x + 8 <= n; x += 8) {
            f8 v[3];
            decode_oct_lanes(simd::load(&in.data[i0 + x]), v);
            for (int k = 0; k < 3; ++k) simd::store(&out[k].data[i0 + x], v[k]);
        }
        for (; x < n; ++x) {
            const vec3 v = decode_oct(in.data[i0 + x]);
            for (int k = 0; k < 3; ++k) out[k].data[i0 + x] = v[k];
        }
    });
}
void decode_rgb8_plane(const Plane<uint32_t>& in, Plane<float> out[3]) {
    for (int k = 0; k < 3; ++k) out[k].resize(in.width, in.height);
    rows(in, [&](size_t i0, size_t n) {
        for (size_t x = 0; x < n; ++x) {
            const vec3 v = decode_rgb8(in.data[i0 + x]);
            for (int k = 0; k < 3; ++k) out[k].data[i0 + x] = v[k];
        }
    });
}
void decode_shininess8_plane(const Plane<uint32_t>& in, Plane<float>& out) {
    out.resize(in.width, in.height);
    rows(in, [&](size_t i0, size_t n) {
        for (size_t x = 0; x < n; ++x) out.data[i0 + x] = decode_shininess8(in.data[i0 + x] >> 24);
    });
}
}  // namespace compact
}  // namespace obscura
