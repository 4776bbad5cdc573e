// Planar tiles: the rule that skips the estimator and the blur where the result is provably 0.
#include <algorithm>
#include <cmath>
#include <vector>

#include "ssao/ssao_internal.h"

namespace obscura::ssao_detail {
// A tile is skipped (raw and blurred O written as exactly 0) when every method but crytek provably
// reads exactly 0 on it. With P_p, n_p a pixel's reconstructed position and view-space normal and
// tau_p = kPlaneTol z_p, every occlusion test of hemisphere, ssdo, hbao and gtao requires the
// sample's surface point B to satisfy n_p . (B - P_p) > tau_p (and gtao writes O = 0 when no
// horizon rose above the tangent plane). So O_p = 0 exactly when every B a sample of p can reach
// within the method's range (|B - P_p| <= 2d point kernels, d hbao/gtao) is within tau_p of p's
// tangent plane. The rule checks that, conservatively, with 8x8-pixel block summaries:
//  * C = the tile grown by the blur radius (so every raw value the blur reads is 0 too); every
//    covered pixel of C has a valid normal within kNormalTol (per component) of the first
//    one's, n0; z_min = the least depth in C.
//  * R = a bound on the screen distance of any sample from its pixel, at depth z_min: gtao
//    screen_radius + 1.3 + 2 px; hbao screen_radius + 2; hemisphere and ssdo, whose points lie
//    within d of P in view space, proj * d * sqrt(1 + tan_half^2) / (z_min - d) + 2 (needs z_min > 2d).
//    R > kMaxSkipRadius: no skip (the check would cost more than it saves).
//  * N = C grown by R: every covered pixel in N (background never occludes) has a valid normal,
//    and the range [lo, hi] of n0 . B over N's covered pixels satisfies
//    (hi - lo) + 16 eps max|B|_1 + 4 sqrt(3) kNormalTol d_range <= tau(z_min) / 2
//    (rounding of the summaries and of the method's own arithmetic, and the normals' spread).
// Crytek is never skipped this way (its depth test is not a tangent-plane test: an open plane reads
// up to 0.1 at grazing angles). AoSettings::skip_planar_tiles = false disables the rule.
// A block summary (kBlockFloats): state, n (view, 3), e_min, e_max, max |B|_1, z_min.
constexpr float kBlockEmpty = 0.f, kBlockPlanar = 1.f, kBlockMixed = 2.f;
constexpr float kNormalTol = 2e-6f;
constexpr float kMaxSkipRadius = 256.f;

// Eight lanes per block row; n0 is the normal of the first covered pixel in scan order, and the
// minima and maxima are exact, so the summary does not depend on the lane order.
// The blocks of one block row are summarised together, image row by image row, so each image row
// of `rect` is one contiguous read per plane. Block by block, each block's eight rows lie in eight
// different pages of each plane, the prefetchers never train, and the pass waited on DRAM; the
// driver therefore passes whole-width bands. Per block the rows are still taken in order, with
// the same stop at the first row that makes it mixed, so every summary is as before.
void summarize_blocks(const AoPassInputs& pass, const TileRect& rect, int bw, float* blocks) {
    static_assert(kBlock == kLanes, "one block row is one batch of lanes");
    struct Acc { f8 lo, hi, bs, zm; float state, n0x, n0y, n0z; };
    thread_local std::vector<Acc> accs;
    const int nb = (rect.x1 - rect.x0 + kBlock - 1) / kBlock;
    if (accs.size() < size_t(nb)) accs.resize(size_t(nb));
    Acc* const acc = accs.data();
    for (int by0 = rect.y0; by0 < rect.y1; by0 += kBlock) {
        const int rows = std::min(by0 + kBlock, rect.y1) - by0;
        {
            const int cx0 = rect.x0;
            for (int j = 0; j < nb; ++j)
                acc[j] = {splat(1e38f), splat(-1e38f), splat(0.f), splat(1e38f), kBlockEmpty, 0.f, 0.f, 0.f};
            int open = nb;  // blocks not yet mixed
            for (int r = 0; r < rows && open > 0; ++r) {
                const float fyr = (float(by0 + r) + 0.5f);
                for (int j = 0; j < nb; ++j) {
                    Acc& a = acc[j];
                    if (a.state == kBlockMixed) continue;
                    const int bx0 = cx0 + j * kBlock, n = std::min(kBlock, rect.x1 - bx0);
                    const size_t i = size_t(by0 + r) * size_t(pass.w) + size_t(bx0);
                    const f8 z = load_n(pass.depth + i, n, pass.bg);
                    const i8 cov = (z < pass.bg) & (z > 0.f);
                    const int m = int(movemask(cov));
                    if (m == 0) continue;
                    const f8 wx = load_n(pass.normal[0] + i, n, 0.f), wy = load_n(pass.normal[1] + i, n, 0.f), wz = load_n(pass.normal[2] + i, n, 0.f);
                    const f8 ax = wx * pass.right.x + wy * pass.right.y + wz * pass.right.z;
                    const f8 ay = wx * pass.up.x + wy * pass.up.y + wz * pass.up.z;
                    const f8 az = wx * pass.forward.x + wy * pass.forward.y + wz * pass.forward.z;
                    const f8 len2 = ax * ax + ay * ay + az * az;
                    const i8 ok = (len2 > 1e-20f) & (len2 < 1e30f);
                    if (any(cov & ~ok)) { a.state = kBlockMixed; --open; continue; }
                    const f8 inv = 1.0f / sqrt(select(ok, len2, splat(1.f)));
                    const f8 vx = ax * inv, vy = ay * inv, vz = az * inv;
                    if (a.state == kBlockEmpty) {  // n0: the first covered pixel in scan order
                        const int l0 = __builtin_ctz(unsigned(m));
                        a.state = kBlockPlanar; a.n0x = vx[l0]; a.n0y = vy[l0]; a.n0z = vz[l0];
                    }
                    const f8 dx = vx - a.n0x, dy = vy - a.n0y, dz = vz - a.n0z;
                    const i8 near = (max(dx, -dx) <= kNormalTol) & (max(dy, -dy) <= kNormalTol) & (max(dz, -dz) <= kNormalTol);
                    if (any(cov & ~near)) { a.state = kBlockMixed; --open; continue; }
                    const f8 fx = to_float(iota(bx0)) + 0.5f;
                    const f8 px = (fx * pass.inv_w2 - 1.0f) * pass.tan_x * z;          // AoPassInputs::unproject_x
                    const f8 py = (1.0f - fyr * pass.inv_h2) * pass.tan_y * z;          // AoPassInputs::unproject_y
                    const f8 e = a.n0x * px + a.n0y * py + a.n0z * z;
                    const f8 b1 = max(px, -px) + max(py, -py) + z;
                    a.lo = min(a.lo, select(cov, e, splat(1e38f))); a.hi = max(a.hi, select(cov, e, splat(-1e38f)));
                    a.bs = max(a.bs, select(cov, b1, splat(0.f))); a.zm = min(a.zm, select(cov, z, splat(1e38f)));
                }
            }
            for (int j = 0; j < nb; ++j) {
                const Acc& a = acc[j];
                const int bx0 = cx0 + j * kBlock;
                float* B = blocks + (size_t(by0 / kBlock) * size_t(bw) + size_t(bx0 / kBlock)) * kBlockFloats;
                float emin = 1e38f, emax = -1e38f, bsum = 0, zmin = 1e38f;
                for (int l = 0; l < kLanes; ++l) {
                    emin = std::min(emin, a.lo[l]); emax = std::max(emax, a.hi[l]); bsum = std::max(bsum, a.bs[l]); zmin = std::min(zmin, a.zm[l]);
                }
                B[0] = a.state; B[1] = a.n0x; B[2] = a.n0y; B[3] = a.n0z; B[4] = emin; B[5] = emax; B[6] = bsum; B[7] = zmin;
            }
        }
    }
}

bool planar_tile(const AoPassInputs& pass, const TileRect& r, int bw, int bh, const float* blocks) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius;
    const int rb = k.blur_radius;
    auto blk = [&](int bx, int by) { return blocks + (size_t(by) * size_t(bw) + size_t(bx)) * kBlockFloats; };
    // C, in blocks.
    const int cx0 = std::max(0, r.x0 - rb) / kBlock, cx1 = (std::min(pass.w, r.x1 + rb) - 1) / kBlock;
    const int cy0 = std::max(0, r.y0 - rb) / kBlock, cy1 = (std::min(pass.h, r.y1 + rb) - 1) / kBlock;
    const float* first = nullptr;
    float zmin = 1e38f;
    for (int by = cy0; by <= cy1; ++by)
        for (int bx = cx0; bx <= cx1; ++bx) {
            const float* B = blk(bx, by);
            if (B[0] == kBlockEmpty) continue;
            if (B[0] != kBlockPlanar) return false;
            if (!first) first = B;
            if (!(std::abs(B[1] - first[1]) <= kNormalTol && std::abs(B[2] - first[2]) <= kNormalTol &&
                  std::abs(B[3] - first[3]) <= kNormalTol))
                return false;
            zmin = std::min(zmin, B[7]);
        }
    if (!first) return false;
    const float n0x = first[1], n0y = first[2], n0z = first[3];
    float R, d_range;
    if (is_horizon_method(k.method)) {
        R = screen_radius(pass, zmin, d) + (k.method == AoMethod::Gtao ? 1.3f : 0.f) + 2.f;
        d_range = 1.01f * d;
    } else {
        if (!(zmin > 2.f * d)) return false;
        const float sx = pass.proj_x * std::sqrt(1.f + pass.tan_x * pass.tan_x), sy = pass.proj_y * std::sqrt(1.f + pass.tan_y * pass.tan_y);
        R = std::max(sx, sy) * d / (zmin - d) + 2.f;
        d_range = 2.01f * d;
    }
    if (!(R <= kMaxSkipRadius)) return false;
    const int ri = int(std::ceil(R)) + rb;
    const int nx0 = std::max(0, r.x0 - ri) / kBlock, nx1 = (std::min(pass.w, r.x1 + ri) - 1) / kBlock;
    const int ny0 = std::max(0, r.y0 - ri) / kBlock, ny1 = (std::min(pass.h, r.y1 + ri) - 1) / kBlock;
    const float budget = 0.5f * kPlaneTol * zmin - 4.f * 1.7320508f * kNormalTol * d_range;
    if (!(budget > 0.f)) return false;
    float lo = 1e38f, hi = -1e38f, bmax = 0.f;
    for (int by = ny0; by <= ny1; ++by)
        for (int bx = nx0; bx <= nx1; ++bx) {
            const float* B = blk(bx, by);
            if (B[0] == kBlockEmpty) continue;
            if (B[0] != kBlockPlanar) return false;
            const float dn = std::max({std::abs(B[1] - n0x), std::abs(B[2] - n0y), std::abs(B[3] - n0z)});
            const float delta = dn * B[6];
            lo = std::min(lo, B[4] - delta);
            hi = std::max(hi, B[5] + delta);
            bmax = std::max(bmax, B[6]);
            if (!((hi - lo) + 16.f * 5.97e-8f * bmax <= budget)) return false;
        }
    return (hi - lo) + 16.f * 5.97e-8f * bmax <= budget;
}
}  // namespace obscura::ssao_detail
