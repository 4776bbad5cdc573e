#pragma once
// fragment.h's arithmetic 8 fragments at a time (AVX2), operation for operation (no FMA, same
// order), so the same bits: the G-buffer resolve (resolve_block) and forward shading
// (frame/ForwardShader) both use it, which keeps forward and deferred beauty bit-identical.
#include <immintrin.h>

#include <cstdint>
#include <cstring>

#include "gbuffer/fragment.h"

namespace obscura {
constexpr int kFragmentLanes = 8;

// `value` in the lanes of `mask`, `old_value` elsewhere: per-triangle inputs into their lanes.
inline __m256 pick(__m256 old_value, float value, __m256 mask) { return _mm256_blendv_ps(old_value, _mm256_set1_ps(value), mask); }

// fragment_depth per lane: min(1 / (1/w), background / 2).
inline __m256 fragment_depth_lanes(__m256 inv_w, float background_depth) {
    const __m256 half = _mm256_set1_ps(background_depth * 0.5f);
    const __m256 depth = _mm256_div_ps(_mm256_set1_ps(1.0f), inv_w);
    return _mm256_blendv_ps(half, depth, _mm256_cmp_ps(depth, half, _CMP_LT_OQ));
}

// b0 x0 + b1 x1 + b2 x2 for axis k of per-lane vertex values x[vertex][axis], left to right as
// glm evaluates it per component.
inline __m256 interpolate_lanes(__m256 b0, __m256 b1, __m256 b2, const __m256 (&x)[3][3], int k) {
    return _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(b0, x[0][k]), _mm256_mul_ps(b1, x[1][k])), _mm256_mul_ps(b2, x[2][k]));
}

// -0.0f in the lanes whose back_facing byte (8 of them) is set, +0.0f elsewhere: xor-ing a
// normal with it reverses the back faces' normals.
inline __m256 back_face_flip(const uint8_t* back_facing) {
    uint64_t bytes;
    std::memcpy(&bytes, back_facing, 8);
    const __m256i back = _mm256_cmpgt_epi32(_mm256_cvtepu8_epi32(_mm_cvtsi64_si128(int64_t(bytes))), _mm256_setzero_si256());
    return _mm256_and_ps(_mm256_castsi256_ps(back), _mm256_set1_ps(-0.0f));
}

// fragment_normal's interpolated branch per lane: safe_normalize of the interpolated vertex
// normals nrm[vertex][axis], sign-flipped where `flip` holds -0.0f (back faces). Returns the
// lanes whose interpolated normal safe_normalize would reject (they need the geometric fallback,
// which the caller takes per lane); those lanes of `out` are meaningless.
inline uint32_t fragment_normal_lanes(__m256 b0, __m256 b1, __m256 b2, const __m256 (&nrm)[3][3], __m256 flip,
                                      __m256 (&out)[3]) {
    const __m256 x = interpolate_lanes(b0, b1, b2, nrm, 0), y = interpolate_lanes(b0, b1, b2, nrm, 1),
                 z = interpolate_lanes(b0, b1, b2, nrm, 2);
    const __m256 len2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)), _mm256_mul_ps(z, z));
    // safe_normalize's test: len2 > 1e-30 and finite (len2 >= 0, so finite is < inf).
    const __m256 usable = _mm256_and_ps(_mm256_cmp_ps(len2, _mm256_set1_ps(1e-30f), _CMP_GT_OQ),
                                        _mm256_cmp_ps(len2, _mm256_set1_ps(INFINITY), _CMP_LT_OQ));
    const __m256 len = _mm256_sqrt_ps(len2);
    const __m256 axes[3] = {x, y, z};
    for (int k = 0; k < 3; ++k) out[k] = _mm256_xor_ps(_mm256_div_ps(axes[k], len), flip);
    return ~uint32_t(_mm256_movemask_ps(usable)) & 0xffu;
}

// fragment_attributes for the first `count` (<= 8) lanes of the arrays (every array holds 8
// defined values). Bit-identical to calling fragment_attributes per lane: lanes with a textured
// material or a normal needing the geometric fallback are handed to it.
void fragment_attributes_lanes(const Scene& scene, const View& view, int count, const uint32_t (&triangle)[kFragmentLanes],
                               const float (&b1)[kFragmentLanes], const float (&b2)[kFragmentLanes],
                               const float (&inv_w)[kFragmentLanes], const uint8_t (&back_facing)[kFragmentLanes],
                               float background_depth, FragmentAttributes (&out)[kFragmentLanes]);
}  // namespace obscura
