#pragma once
// fragment.h's arithmetic 8 fragments at a time (core/simd.h's lanes), operation for operation
// (no FMA, same order), so the same bits: the G-buffer resolve (resolve_block) and forward
// shading (frame/ForwardShader) both use it, which keeps forward and deferred beauty bit-identical.
#include <cstdint>

#include "core/simd.h"
#include "gbuffer/fragment.h"

namespace obscura {
constexpr int kFragmentLanes = simd::kLanes;

// `value` in the lanes of `mask`, `old_value` elsewhere: per-triangle inputs into their lanes.
inline simd::f8 pick(simd::f8 old_value, float value, simd::m8 mask) { return simd::select(mask, simd::splat(value), old_value); }

// fragment_depth per lane: min(1 / (1/w), background / 2).
inline simd::f8 fragment_depth_lanes(simd::f8 inv_w, float background_depth) {
    const simd::f8 half = simd::splat(background_depth * 0.5f);
    const simd::f8 depth = 1.0f / inv_w;
    return simd::select(depth < half, depth, half);
}

// b0 x0 + b1 x1 + b2 x2 for axis k of per-lane vertex values x[vertex][axis], left to right as
// glm evaluates it per component.
inline simd::f8 interpolate_lanes(simd::f8 b0, simd::f8 b1, simd::f8 b2, const simd::f8 (&x)[3][3], int k) {
    return b0 * x[0][k] + b1 * x[1][k] + b2 * x[2][k];
}

// -0.0f in the lanes whose back_facing byte (8 of them) is set, +0.0f elsewhere: xor-ing a
// normal with it reverses the back faces' normals.
inline simd::f8 back_face_flip(const uint8_t* back_facing) {
    return simd::keep(simd::widen_bytes(back_facing) > 0, simd::splat(-0.0f));
}

// fragment_normal's interpolated branch per lane: safe_normalize of the interpolated vertex
// normals nrm[vertex][axis], sign-flipped where `flip` holds -0.0f (back faces). Returns the
// lanes whose interpolated normal safe_normalize would reject (they need the geometric fallback,
// which the caller takes per lane); those lanes of `out` are meaningless.
inline uint32_t fragment_normal_lanes(simd::f8 b0, simd::f8 b1, simd::f8 b2, const simd::f8 (&nrm)[3][3], simd::f8 flip,
                                      simd::f8 (&out)[3]) {
    const simd::f8 x = interpolate_lanes(b0, b1, b2, nrm, 0), y = interpolate_lanes(b0, b1, b2, nrm, 1),
                   z = interpolate_lanes(b0, b1, b2, nrm, 2);
    const simd::f8 len2 = x * x + y * y + z * z;
    // safe_normalize's test: len2 > 1e-30 and finite (len2 >= 0, so finite is < inf).
    const simd::m8 usable = (len2 > 1e-30f) & (len2 < INFINITY);
    const simd::f8 len = simd::sqrt(len2);
    const simd::f8 axes[3] = {x, y, z};
    for (int k = 0; k < 3; ++k) out[k] = simd::bit_xor(axes[k] / len, flip);
    return ~simd::movemask(usable) & 0xffu;
}

// fragment_attributes for the first `count` (<= 8) lanes of the arrays (every array holds 8
// defined values). Bit-identical to calling fragment_attributes per lane: lanes with a textured
// material or a normal needing the geometric fallback are handed to it.
void fragment_attributes_lanes(const Scene& scene, const View& view, int count, const uint32_t (&triangle)[kFragmentLanes],
                               const float (&b1)[kFragmentLanes], const float (&b2)[kFragmentLanes],
                               const float (&inv_w)[kFragmentLanes], const uint8_t (&back_facing)[kFragmentLanes],
                               float background_depth, FragmentAttributes (&out)[kFragmentLanes]);
}  // namespace obscura
