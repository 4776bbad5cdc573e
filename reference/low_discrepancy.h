#pragma once
// 2D low-discrepancy samples for the reference AO: the first two dimensions of the Sobol
// sequence, each Owen-scrambled by a hash (Burley 2020, "Practical Hash-based Owen Scrambling",
// JCGT 9(4); the hash is Vegdahl's improvement of Laine & Karras 2011, as in pbrt-v4's
// FastOwenScrambler). The unscrambled pair is a (0,2)-sequence: every prefix of 2^m points puts
// one point in each of the 2^m elementary intervals of every shape; Owen scrambling keeps that
// and makes each point uniformly distributed, so the estimator stays unbiased while its variance
// falls as O(N^-3/2) for integrands with smooth discontinuities (Owen 1997) instead of O(N^-1).
// Integer arithmetic only, a pure function of (index, seed): identical on any thread.
#include <cmath>
#include <cstdint>

#include "core/math.h"
#include "core/random.h"

namespace obscura::ld {
inline uint32_t reverse_bits(uint32_t v) {
    v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
    v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
    v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
    v = ((v >> 8) & 0x00ff00ffu) | ((v & 0x00ff00ffu) << 8);
    return (v >> 16) | (v << 16);
}
// Sobol dimension 0 is the van der Corput sequence (identity generator matrix, bit-reversed).
inline uint32_t sobol_dim0(uint32_t index) { return reverse_bits(index); }
// Sobol dimension 1: the generator matrix is the Pascal matrix mod 2, whose columns are produced
// by v ^= v >> 1 (Kollig & Keller 2002, "Efficient Multidimensional Sampling").
inline uint32_t sobol_dim1(uint32_t index) {
    uint32_t result = 0;
    for (uint32_t v = 1u << 31; index != 0; index >>= 1, v ^= v >> 1)
        if (index & 1u) result ^= v;
    return result;
}
// Nested uniform (Owen) scramble of a 32-bit fixed-point value: each bit is flipped by a hash of
// the bits above it. The hash works on bit-reversed values, where "above" becomes "below",
// which is what a multiply-xorshift hash can mix; owen_hash_reversed is that hash alone.
inline uint32_t owen_hash_reversed(uint32_t v, uint32_t seed) {
    v ^= v * 0x3d20adeau;
    v += seed;
    v *= (seed >> 16) | 1u;
    v ^= v * 0x05526c56u;
    v ^= v * 0x53a22864u;
    return v;
}
inline uint32_t owen_scramble(uint32_t v, uint32_t seed) { return reverse_bits(owen_hash_reversed(reverse_bits(v), seed)); }
// Sample `index` of the scrambled pair in [0, 1)^2 (24-bit floats, never 1).
inline vec2 owen_sobol_2d(uint32_t index, uint32_t seed0, uint32_t seed1) {
    return {to_unit_float(owen_scramble(sobol_dim0(index), seed0)), to_unit_float(owen_scramble(sobol_dim1(index), seed1))};
}

// sin and cos of a in [-pi/4, pi/4] by their Taylor polynomials (truncation below 2e-9, under
// float rounding). Plain arithmetic instead of libm: the same bits scalar or vectorized, and
// about ten times cheaper than sincosf, which dominated ray generation.
inline void sincos_quarter(float a, float& s, float& c) {
    float a2 = a * a;
    s = a * (1.0f + a2 * (-1.0f / 6.0f + a2 * (1.0f / 120.0f + a2 * (-1.0f / 5040.0f + a2 * (1.0f / 362880.0f)))));
    c = 1.0f + a2 * (-0.5f + a2 * (1.0f / 24.0f + a2 * (-1.0f / 720.0f + a2 * (1.0f / 40320.0f + a2 * (-1.0f / 3628800.0f)))));
}

// Shirley & Chiu 1997, "A Low Distortion Map Between Disk and Square": area-preserving and
// continuous, so the square's stratification survives onto the disk. Written with selects only
// so that loops over samples vectorize. With a = pi/4 * minor/major, the point is
// r (cos a, sin a) when |x| is the major axis and r (sin a, cos a) otherwise.
// Plain floats rather than glm types, which keep GCC 12 from vectorizing loops over samples.
inline void concentric_disk(float u0, float u1, float& dx, float& dy) {
    float ox = 2.0f * u0 - 1.0f, oy = 2.0f * u1 - 1.0f;
    bool x_major = std::fabs(ox) > std::fabs(oy);
    float major = x_major ? ox : oy, minor = x_major ? oy : ox;
    // |minor| <= |major|, so major = 0 means the centre, minor = 0 and 0 / 1e-30 = 0. Clamping
    // the divisor instead of testing it keeps the loop free of branches (a guarded division
    // must not be executed speculatively, so the compiler would not vectorize it).
    // (Selects, not std::fmax, whose NaN rules GCC 12 will not vectorize.)
    float magnitude = std::fabs(major) > 1e-30f ? std::fabs(major) : 1e-30f;
    float ratio = minor / std::copysign(magnitude, major);
    float s, c;
    sincos_quarter(0.785398163397448f * ratio, s, c);
    float rc = major * c, rs = major * s;
    dx = x_major ? rc : rs;
    dy = x_major ? rs : rc;
}
// Malley's method: a uniform disk point lifted to the hemisphere is cosine-distributed, pdf
// cos(theta)/pi, so the estimator of O is just the occluded fraction. Local frame, z = normal.
inline void cosine_hemisphere(float u0, float u1, float& x, float& y, float& z) {
    concentric_disk(u0, u1, x, y);
    float z2 = 1.0f - x * x - y * y;
    z = std::sqrt(z2 > 0.0f ? z2 : 0.0f);
}
inline vec3 cosine_hemisphere(vec2 u) {
    vec3 l;
    cosine_hemisphere(u.x, u.y, l.x, l.y, l.z);
    return l;
}

// Sobol dimension 1, bit-reversed, for indices [0, n): the same for every pixel, so computed once
// per pass; dimension 0 reversed is the index itself.
inline void sobol_dim1_reversed_table(int n, uint32_t* out) {
    for (int k = 0; k < n; ++k) out[k] = reverse_bits(sobol_dim1(uint32_t(k)));
}
// cosine_hemisphere(owen_sobol_2d(k, seed0, seed1)) for k in [0, n), bit for bit, into arrays:
// a branch-free loop the compiler vectorizes.
inline void cosine_hemisphere_samples(int n, const uint32_t* __restrict sobol1_reversed, uint32_t seed0, uint32_t seed1,
                                      float* __restrict x, float* __restrict y, float* __restrict z) {
    for (int k = 0; k < n; ++k) {
        float u0 = to_unit_float(reverse_bits(owen_hash_reversed(uint32_t(k), seed0)));
        float u1 = to_unit_float(reverse_bits(owen_hash_reversed(sobol1_reversed[k], seed1)));
        cosine_hemisphere(u0, u1, x[k], y[k], z[k]);
    }
}
// The same for indices [first, first + n) (sobol1_reversed holds the table from index 0).
inline void cosine_hemisphere_samples_from(uint32_t first, int n, const uint32_t* __restrict sobol1_reversed, uint32_t seed0,
                                           uint32_t seed1, float* __restrict x, float* __restrict y, float* __restrict z) {
    for (int k = 0; k < n; ++k) {
        const uint32_t index = first + uint32_t(k);
        float u0 = to_unit_float(reverse_bits(owen_hash_reversed(index, seed0)));
        float u1 = to_unit_float(reverse_bits(owen_hash_reversed(sobol1_reversed[index], seed1)));
        cosine_hemisphere(u0, u1, x[k], y[k], z[k]);
    }
}
}  // namespace obscura::ld
