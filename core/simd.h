#pragma once
// The renderer's one SIMD vocabulary: eight float or int32 lanes (one AVX2 register, the
// x86-64-v3 baseline the build targets), four double or int64 lanes, and the operations the lane
// loops need that GCC's vector extensions do not spell (select, masked gather, partial loads and
// stores, square root, explicit FMA, widening and narrowing).
//
// Bit-identity rests on what is here and what is not:
//  * Arithmetic is the vector extensions' operators (+ - * /), each one IEEE operation lane by
//    lane, exactly as the scalar expression with the same order. The build compiles with
//    -ffp-contract=off, so a * b + c stays two roundings; fma() is the only fused form and is
//    used only where the code means one rounding. Nothing here approximates (no rcp, rsqrt).
//  * Comparisons are the operators too (a < b on f8 gives an m8: all ones where true, zero
//    where false, false on NaN except for !=). Masks are always such all-ones-or-zero lanes;
//    select, keep, any, movemask and gather_masked assume it.
//  * min/max are written as the comparisons they stand for (min(a, b) = a < b ? a : b, which is
//    also what vminps computes): which operand wins on NaN or on +0/-0 is part of the result.
//  * splat keeps the sign of zero (f8{} + x would turn -0 into +0).
// A lane's result thus depends only on that lane's inputs, whatever the lane count or order.
//
// Own header rather than Highway (Debian ships 1.0.3): the loops need only the baseline's
// eight lanes, and the bits must be the same on every x86-64-v3 machine; Highway's dynamic
// dispatch would pick wider targets on AVX-512 machines, and under -march=x86-64-v3 alone its
// static dispatch falls back to 4 lanes (its AVX2 target also wants AES and PCLMUL). Measured
// against it on the shading light loop: ARCHITECTURE.md, "SIMD" (bench/simd_vs_highway.cpp).
#include <immintrin.h>

#include <cstdint>
#include <cstring>

namespace obscura::simd {
constexpr int kLanes = 8;
typedef float f8 __attribute__((vector_size(32)));
typedef int32_t i8 __attribute__((vector_size(32)));  // int lanes and lane masks
typedef i8 m8;                                        // a lane mask: all ones (true) or zero per lane
typedef double d4 __attribute__((vector_size(32)));
typedef int64_t q4 __attribute__((vector_size(32)));  // int64 lanes and masks of d4 comparisons
// Width-neutral names for the lane types, so that code written once (shading/shade_kernel.h) can
// be compiled against this vocabulary or core/simd_wide.h's 16 lanes: vd holds half a vf's lanes
// as doubles (widen splits a vf into two).
using vf = f8;
using vi = i8;
using vm = m8;
using vd = d4;
using vq = q4;

// ---- construction, loads, stores ------------------------------------------------------------
inline f8 splat(float x) { return f8{x, x, x, x, x, x, x, x}; }
inline i8 splat_i(int32_t x) { return i8{x, x, x, x, x, x, x, x}; }
inline d4 splat_d(double x) { return d4{x, x, x, x}; }
// x, x + 1, ..., x + 7: a row's pixel indices (to_float(iota(x)) + 0.5f are their centres, float(x + l) + 0.5f).
inline i8 iota(int32_t x) { return i8{x, x + 1, x + 2, x + 3, x + 4, x + 5, x + 6, x + 7}; }

// Unaligned whole-vector loads and stores (memcpy: no alignment or aliasing assumption).
inline f8 load(const float* p) { f8 v; std::memcpy(&v, p, sizeof v); return v; }
inline i8 load(const int32_t* p) { i8 v; std::memcpy(&v, p, sizeof v); return v; }
inline i8 load(const uint32_t* p) { i8 v; std::memcpy(&v, p, sizeof v); return v; }
inline d4 load(const double* p) { d4 v; std::memcpy(&v, p, sizeof v); return v; }
inline void store(float* p, f8 v) { std::memcpy(p, &v, sizeof v); }
inline void store(int32_t* p, i8 v) { std::memcpy(p, &v, sizeof v); }
inline void store(uint32_t* p, i8 v) { std::memcpy(p, &v, sizeof v); }
inline void store(double* p, d4 v) { std::memcpy(p, &v, sizeof v); }
// The first n <= kLanes values at p; lanes from n on hold `pad`. Reads only p[0..n).
inline f8 load_n(const float* p, int n, float pad) {
    if (n == kLanes) return load(p);
    f8 v = splat(pad);
    for (int l = 0; l < n; ++l) v[l] = p[l];
    return v;
}
// Writes only p[0..n).
inline void store_n(float* p, int n, f8 v) {
    if (n == kLanes) return store(p, v);
    for (int l = 0; l < n; ++l) p[l] = v[l];
}
// 32 bytes from src (any alignment) to dst (32-byte aligned) with a non-temporal store: the line
// goes to memory without being read into the cache first. The bytes are those of a memcpy; they
// are visible to other threads only after store_fence().
inline void stream_copy32(void* dst, const void* src) {
    _mm256_stream_si256(static_cast<__m256i*>(dst), _mm256_loadu_si256(static_cast<const __m256i*>(src)));
}
// Orders every earlier non-temporal store before any later store (sfence): a task that streamed
// its output calls it before it reports that it is done.
inline void store_fence() { _mm_sfence(); }
// Eight bytes widened to eight int32 lanes (zero-extended).
inline i8 widen_bytes(const uint8_t* p) {
    uint64_t bytes;
    std::memcpy(&bytes, p, 8);
    return (i8)_mm256_cvtepu8_epi32(_mm_cvtsi64_si128(int64_t(bytes)));
}

// p[idx] in the lanes of `mask` (one vgatherdps: GCC's generic tuning would otherwise emit eight
// scalar loads), `fallback` elsewhere; masked-off lanes read no memory, so their idx may be anything.
inline f8 gather_masked(const float* p, i8 idx, m8 mask, float fallback) {
    return (f8)_mm256_mask_i32gather_ps((__m256)splat(fallback), p, (__m256i)idx, (__m256)mask, 4);
}

// ---- masks ------------------------------------------------------------------------------------
inline f8 select(m8 m, f8 a, f8 b) { return m ? a : b; }  // a where m, else b
inline i8 select(m8 m, i8 a, i8 b) { return m ? a : b; }
// a where m, else +0: a bitwise and, so no arithmetic on a (NaN & 0 is +0, not NaN).
inline f8 keep(m8 m, f8 a) { return (f8)((m8)a & m); }
inline uint32_t movemask(m8 m) { return uint32_t(_mm256_movemask_ps((__m256)m)); }  // bit l = lane l
inline uint32_t movemask(q4 m) { return uint32_t(_mm256_movemask_pd((__m256d)m)); }
inline bool any(m8 m) { return movemask(m) != 0; }
// Sign bits of four doubles (bit l = lane l): for exact integers, which are never -0 when they
// come from sums of integers, the lanes holding a negative value.
inline uint32_t sign_bits(d4 x) { return uint32_t(_mm256_movemask_pd((__m256d)x)); }
// All ones in the lanes whose bit is set in `bits` (bit l = lane l).
inline m8 lane_mask(uint32_t bits) {
    const i8 lane_bit = {1, 2, 4, 8, 16, 32, 64, 128};
    return (splat_i(int32_t(bits)) & lane_bit) == lane_bit;
}
// The same for eight byte lanes in one word: byte l is 0xff where bit l of `bits` is set, else 0
// (pdep spreads the eight bits to the bytes' low bits; BMI2 is part of x86-64-v3).
inline uint64_t byte_lane_mask(uint32_t bits) { return _pdep_u64(bits, 0x0101010101010101ull) * 0xffu; }

// Bitwise operations on float lanes (sign flips, masking), no arithmetic.
inline f8 bit_and(f8 a, f8 b) { return (f8)((i8)a & (i8)b); }
inline f8 bit_or(f8 a, f8 b) { return (f8)((i8)a | (i8)b); }
inline f8 bit_xor(f8 a, f8 b) { return (f8)((i8)a ^ (i8)b); }
inline d4 bit_or(d4 a, d4 b) { return (d4)((q4)a | (q4)b); }

// ---- arithmetic beyond the operators ----------------------------------------------------------
inline f8 min(f8 a, f8 b) { return a < b ? a : b; }
inline f8 max(f8 a, f8 b) { return a > b ? a : b; }
// max(x, 0) then min(., 1): NaN gives 0.
inline f8 clamp01(f8 x) { return min(max(x, splat(0.f)), splat(1.f)); }
// std::clamp(x, lo, hi)'s comparisons, lane by lane: a NaN x stays NaN, as there.
inline f8 clamp(f8 x, float lo, float hi) { return select(x < lo, splat(lo), select(splat(hi) < x, splat(hi), x)); }
inline f8 sqrt(f8 x) { return (f8)_mm256_sqrt_ps((__m256)x); }
inline d4 max(d4 a, d4 b) { return a > b ? a : b; }  // vmaxpd's rule: b when either is NaN
// Each double rounded to the nearest integer, ties to even, whatever the current rounding mode
// (as std::nearbyint in the default mode); raises no exception.
inline d4 round_nearest(d4 x) { return (d4)_mm256_round_pd((__m256d)x, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
// a b + c with one rounding; only where the code means it (see the top of the file).
inline f8 fma(f8 a, f8 b, f8 c) { return (f8)_mm256_fmadd_ps((__m256)a, (__m256)b, (__m256)c); }
inline d4 fma(d4 a, d4 b, d4 c) { return (d4)_mm256_fmadd_pd((__m256d)a, (__m256d)b, (__m256d)c); }
inline d4 fma(d4 a, double b, double c) { return fma(a, splat_d(b), splat_d(c)); }
inline f8 dot(const f8 a[3], const f8 b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// ---- conversions ------------------------------------------------------------------------------
inline i8 to_int(f8 x) { return __builtin_convertvector(x, i8); }    // truncation toward zero, as int(float)
// Each float rounded to the nearest int32 in the current rounding mode (ties to even in the
// default mode, as std::lrint); NaN and values outside the int32 range give INT32_MIN (cvtps2dq).
inline i8 round_to_int(f8 x) { return (i8)_mm256_cvtps_epi32((__m256)x); }
inline f8 to_float(i8 x) { return __builtin_convertvector(x, f8); }  // as float(int)
// Each float to double (exact), lanes 0-3 into lo, 4-7 into hi.
inline void widen(f8 x, d4& lo, d4& hi) {
    lo = (d4)_mm256_cvtps_pd(_mm256_castps256_ps128((__m256)x));
    hi = (d4)_mm256_cvtps_pd(_mm256_extractf128_ps((__m256)x, 1));
}
inline void widen(i8 x, d4& lo, d4& hi) {
    lo = (d4)_mm256_cvtepi32_pd(_mm256_castsi256_si128((__m256i)x));
    hi = (d4)_mm256_cvtepi32_pd(_mm256_extracti128_si256((__m256i)x, 1));
}
// Each double rounded to the nearest float (one IEEE rounding, as float(double)), lo into lanes 0-3.
inline f8 narrow(d4 lo, d4 hi) {
    return (f8)_mm256_set_m128(_mm256_cvtpd_ps((__m256d)hi), _mm256_cvtpd_ps((__m256d)lo));
}
}  // namespace obscura::simd
