#pragma once
// Eight shading points at once: the lane types and operations of core/simd.h, and the power the
// specular lobe needs. Internal to shading/ (shading.cpp includes it).
//
// Bit-identity rests on two facts. The operations used are IEEE ones (+ - * / and sqrt are
// correctly rounded lane by lane, exactly as their scalar forms; explicit FMAs are single
// roundings everywhere), so a lane's result depends only on that lane's inputs. And every caller
// (deferred, forward, transparency, --pixel, the tests) goes through this one lane code, a single
// point being eight copies of itself: there is no second, scalar, formulation to drift apart.
#include "core/simd.h"

namespace obscura::lanes {
using namespace simd;  // the vocabulary: f8, m8, d4, q4, select, keep, widen, narrow, ...

// log2 of m in [sqrt(1/2), sqrt(2)) plus the integer k (as double), in double precision:
// ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| <= 0.1716, s^2 <= 0.02944. The atanh series
// 2 (s + s^3/3 + ... + s^11/11) leaves a relative error below s^12/13 <= 5e-11 (m - 1 is exact,
// so s and the result keep their relative accuracy as m approaches 1).
inline d4 log2_reduced(d4 m, d4 k) {
    d4 s = (m - 1.0) / (m + 1.0);
    d4 z = s * s, z2 = z * z;
    // 1 + z/3 + z^2/5 + ... + z^5/11, in Estrin's order (shorter dependency chain than Horner's).
    d4 p01 = fma(z, 1.0 / 3, 1.0), p23 = fma(z, 1.0 / 7, 1.0 / 5), p45 = fma(z, 1.0 / 11, 1.0 / 9);
    d4 p = fma(z2, fma(z2, p45, p23), p01);
    return fma(s * p, splat_d(2.0 / 0.69314718055994530942), k);  // 2 atanh(s) / ln 2 + k
}
// 2^y for y <= ~0 in double: y is clamped at -160 (2^-160 rounds to float 0), split as
// y = j + f with j = round(y), |f| <= 1/2; 2^f = e^(f ln 2) by its Taylor series to degree 7
// (remainder below (ln2/2)^8/8! e^0.35 = 7.5e-9 relative); 2^j is built in the exponent bits.
inline d4 exp2_nonpositive(d4 y) {
    y = max(y, splat_d(-160.0));
    d4 j = round_nearest(y);
    d4 f = y - j;
    // sum of (f ln2)^n / n! for n = 0..7, in Estrin's order.
    constexpr double l1 = 0.69314718055994530942, l2 = l1 * l1 / 2, l3 = l2 * l1 / 3, l4 = l3 * l1 / 4,
                     l5 = l4 * l1 / 5, l6 = l5 * l1 / 6, l7 = l6 * l1 / 7;
    d4 f2 = f * f, f4 = f2 * f2;
    d4 lo = fma(f2, fma(f, l3, l2), fma(f, l1, 1.0));
    d4 hi = fma(f2, fma(f, l7, l6), fma(f, l5, l4));
    d4 p = fma(f4, hi, lo);
    // j + 2^52 + 1023 holds the biased exponent j + 1023 (in [863, 1024]) in its low mantissa bits.
    constexpr double magic = 4503599627370496.0 + 1023.0;
    q4 biased = (q4)(j + magic) - (q4)splat_d(4503599627370496.0);
    return p * (d4)(biased << 52);
}

// x^e for x in [0, ~1] and e in [1/2, 5000] (the specular lobe's (h.n)^alpha is evaluated as
// ((h.n)^2)^(alpha/2)): exp2(e log2 x) carried in double, rounded once to float. The result has
// a relative error below 1 ulp of float (0.5 for the final rounding, ~0.15 before it: the log's
// 5e-11 relative error times |e log2 x| <= 160, and the exponential's 7.5e-9), and
// tests/test_shading.cpp sweeps it against the double-precision std::pow. x = 0 gives 0.
// Lanes holding anything else (negative, NaN, Inf) give unspecified finite-or-not values and
// must be masked off by the caller; no lane affects another.
inline f8 pow_unit(f8 x, d4 e_lo, d4 e_hi) {
    // Subnormal x: scale by 2^24 first so the exponent field is the real exponent.
    m8 subnormal = x < 0x1p-126f;
    f8 xs = select(subnormal, x * 0x1p24f, x);
    // x = 2^k m with m in [sqrt(1/2), sqrt(2)): subtract sqrt(1/2)'s bits so the exponent field
    // of the difference is k (Cephes/SLEEF's reduction).
    m8 bits = (m8)xs;
    m8 k = (bits - 0x3f3504f3) >> 23;  // arithmetic shift
    f8 m = (f8)(bits - (k << 23));
    k = k - (subnormal & 24);
    d4 m_lo, m_hi, k_lo, k_hi;
    widen(m, m_lo, m_hi);
    widen(k, k_lo, k_hi);
    d4 lo = exp2_nonpositive(e_lo * log2_reduced(m_lo, k_lo));
    d4 hi = exp2_nonpositive(e_hi * log2_reduced(m_hi, k_hi));
    return keep(x > 0.0f, narrow(lo, hi));
}
}  // namespace obscura::lanes
