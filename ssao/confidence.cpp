// Hybrid AO's confidence test: does the depth buffer hold what gtao's horizon search needs at a
// pixel? It replays gtao's search (the same slices, steps, per-cell rotations and jitter, the same
// screen radius and tap pixels as horizon_estimators.cpp) and, instead of horizons, asks two
// questions of each tap. A pixel is confident (1) when no tap fails either; else 0. Uncovered
// pixels read 1: both gtao and the ray tracer give them O = 0, so there is nothing to trace.
//
// (a) Off screen: the tap's pixel lies outside the image. gtao then reads nothing there, and an
//     occluder there (beside or behind the camera's frustum) is missed.
// (b) Hidden ball: the tap's view ray has a segment inside the d-ball around the pixel's point p
//     and above p's tangent plane (the part of the ball that can occlude p's hemisphere), and the
//     depth buffer's surface on that ray lies entirely in front of the segment (its view depth is
//     less than the segment's near end). The depth buffer then says nothing about the segment: it
//     is behind a foreground surface that is itself farther than d from p, so gtao ignores that
//     surface and assumes nothing is behind it. This is the one-layer limitation McGuire et al.
//     discuss ("Scalable Ambient Obscurance", HPG 2012; Mara, McGuire et al., "Fast Global
//     Illumination Approximations on Deep G-Buffers", 2014, for the second layer that fixes it)
//     and that XeGTAO's thin-occluder compensation (Intel, 2021) only softens, by letting samples
//     far in front along the view direction count less.
//     A surface inside the ball is different: gtao counts it as an occluder and assumes it is
//     solid behind (its height-field model); that assumption is gtao's, and is not flagged. A tap
//     on the background, or one whose surface lies behind the segment, saw the segment empty.
//     A hidden segment matters only if it could raise gtao's horizon: along a view ray, points
//     farther from the eye are seen from p at a larger angle from V (the ray passes through the
//     eye), so the segment's highest point is where it begins. The pixel is flagged when, on some
//     side of some slice, that point is above the side's horizon (the highest surface point within
//     d above the tangent plane, as a cosine to V, over all the side's taps). Behind a near wall
//     that already bounds the horizon, a hidden segment changes nothing gtao would compute.
//     And the surface hiding it must be cut off from p: the search, from p out to the tap, has
//     crossed a depth jump of more than d between consecutive samples (p, then the taps in order
//     of offset; the background counts as a jump). A segment hidden behind a surface that joins
//     p's own without a jump (the floor below a wall pixel, seen past the corner) lies behind
//     that surface as seen from p too; a jump (a silhouette, a step) is the depth buffer's
//     discontinuity, where one layer of depth is not enough.
// (c) Layer gap: with the deep G-buffer's second layer Z2 (per pixel the nearest surface at least
//     the separation D behind the first, Mara et al. 2016), a tap's ray is known empty from
//     Z1 + D to Z2 and a surface at Z2 is seen. A segment hidden by Z1 as in (b) is then seen
//     when it begins beyond the gap (s0 >= Z1 + D) and Z2 does not hide it too (Z2 >= s0: Z2
//     inside the ball is an occluder gtao reads from the second layer, beyond it the segment is
//     empty). Else it begins in the gap [Z1, Z1 + D), which neither layer sees, or behind Z2:
//     the pixel is flagged as in (b). Without Z2 every hidden segment is unseen.
//
// Deterministic: every pixel's value is a pure function of the G-buffer, tiles write disjoint
// pixels, and nothing is accumulated across pixels.
#include <algorithm>
#include <cmath>

#include "core/check.h"
#include "gbuffer/gbuffer.h"
#include "ssao/ssao_internal.h"

namespace obscura {
using namespace ssao_detail;
namespace {
// Test (b) for one tap: p, n the pixel's view-space point and unit normal, tau its tangent-plane
// tolerance, (rx, ry, 1) the tap pixel's view ray at depth 1, zt the depth buffer's depth there.
// On true, s0_out is the view depth where the hidden segment begins.
bool hidden_ball_segment(float px, float py, float pz, float nx, float ny, float nz, float tau, float d,
                         float rx, float ry, float zt, float& s0_out) {
    // Points t (rx, ry, 1) inside the ball: A t^2 - 2 B t + C <= 0.
    const float A = rx * rx + ry * ry + 1.f;
    const float B = rx * px + ry * py + pz;
    const float C = px * px + py * py + pz * pz - d * d;
    const float disc = B * B - A * C;
    if (!(disc > 0.f)) return false;  // the ray misses the ball: nothing there matters
    const float root = std::sqrt(disc);
    float s0 = (B - root) / A, s1 = (B + root) / A;
    // Above the tangent plane: n . (t r - p) > tau, i.e. a t > b.
    const float a = nx * rx + ny * ry + nz;
    const float b = nx * px + ny * py + nz * pz + tau;
    if (a > 0.f) s0 = std::max(s0, b / a);
    else if (a < 0.f) s1 = std::min(s1, b / a);
    else if (!(0.f > b)) return false;
    s0 = std::max(s0, 0.f);
    if (!(s0 < s1)) return false;  // no part of the ball above the plane on this ray
    s0_out = s0;
    return zt < s0;
}

// (c): is a segment hidden behind the first layer at zt, beginning at s0, seen by the second
// layer z2 (the background when there is none) with separation sep?
bool seen_by_second_layer(float zt, float z2, float s0, float sep) { return s0 >= zt + sep && z2 >= s0; }
}  // namespace

void compute_ao_confidence(const AoSettings& settings, const View& view, const GBuffer& gb, Plane<float>& confidence,
                           const Plane<float>* second_depth, float layer_separation) {
    const int w = gb.width, h = gb.height;
    const size_t count = size_t(std::max(w, 0)) * size_t(std::max(h, 0));
    OBSCURA_CHECK(!second_depth || second_depth->data.size() == count, "compute_ao_confidence: Z2 differs in size from the G-buffer");
    const float* const z2 = second_depth ? second_depth->data.data() : nullptr;
    const float sep = std::isfinite(layer_separation) ? std::max(layer_separation, 0.f) : 0.f;
    OBSCURA_CHECK(w > 0 && h > 0 && gb.depth.data.size() == count && gb.normal[0].data.size() == count &&
                      gb.normal[1].data.size() == count && gb.normal[2].data.size() == count,
                  "compute_ao_confidence needs depth and normal planes of the G-buffer's size");
    AoSettings gtao = settings;
    gtao.method = AoMethod::Gtao;
    const AoFrameConstants k = make_ao_frame_constants(gtao, view);
    const AoPassInputs pass = make_pass_inputs(k, view, gb, AoInputs{});
    confidence.resize(w, h, 1.f);
    if (k.radius <= 0.f) return;  // gtao reads O = 0 everywhere, as the integral over no distance does
    const float d = k.radius;
    const int nd = k.directions, ns = k.steps;
    float* const out = confidence.data.data();
    parallel_for_tiles(TileGrid(w, h), [&](const TileRect& r, int) {
        for_each_batch<true>(pass, r, [&](const Batch& b, int i0, int n) {
            int any_valid = 0;
            for (int l = 0; l < n; ++l) any_valid |= b.valid[l];
            if (!any_valid) {
                std::fill(out + i0, out + i0 + n, 1.f);
                return;
            }
            float radius_px[kLanes];
            for (int l = 0; l < kLanes; ++l) radius_px[l] = screen_radius(pass, b.pz[l], d);
            int low[kLanes] = {};
            for (int slice = 0; slice < nd; ++slice)
                for (int side = 0; side < 2; ++side) {
                    // Per lane: the side's horizon (cosine to V of the highest surface point within
                    // d above the tangent plane), and the highest entry point of a hidden segment.
                    float horizon[kLanes], hidden[kLanes], prev_z[kLanes];
                    int crossed[kLanes];  // the search crossed a depth jump of more than d so far
                    for (int l = 0; l < kLanes; ++l) { horizon[l] = hidden[l] = -2.f; prev_z[l] = b.pz[l]; crossed[l] = 0; }
                    // Two marches over the side's taps: first (a), the jumps and the hidden
                    // segments; then, only for lanes that found a hidden segment, the horizon
                    // (most pixels find none and skip its square roots and divisions).
                    auto march = [&](bool horizons) {
                        for (int s = 0; s < ns; ++s) {
                            // gtao_batch's tap positions, in its lane arithmetic (same bits).
                            f8 fr, dc, ds;
                            for (int l = 0; l < kLanes; ++l) {
                                const int e = b.cell[l] * nd + slice;
                                fr[l] = k.step_fraction[size_t(e * ns + s)];
                                dc[l] = k.dir_cos[size_t(e)]; ds[l] = k.dir_sin[size_t(e)];
                            }
                            const f8 off = fr * load(radius_px) + 1.3f;
                            const f8 ox = dc * off, oy = -ds * off;
                            f8 cx = to_float(iota(b.x)) + 0.5f, cy = splat(float(b.y) + 0.5f);
                            cx = side == 0 ? cx + ox : cx - ox;
                            cy = side == 0 ? cy + oy : cy - oy;
                            for (int l = 0; l < n; ++l) {
                                if (!b.valid[l] || low[l] || (horizons && hidden[l] == -2.f)) continue;
                                const float tx = cx[l], ty = cy[l];
                                if (!(tx >= 0.f && tx < pass.fw && ty >= 0.f && ty < pass.fh)) { low[l] = 1; continue; }  // (a)
                                const int ix = int(tx), iy = int(ty);
                                const float zt = pass.depth[iy * w + ix];
                                const bool surface = zt < pass.bg && zt > 0.f;
                                if (!horizons) {
                                    crossed[l] |= !surface || std::fabs(zt - prev_z[l]) > d ? 1 : 0;
                                    prev_z[l] = surface ? zt : pass.bg;
                                }
                                if (!surface) continue;  // background: the ray saw the ball empty
                                const float rx = pass.unproject_x(float(ix) + 0.5f, 1.f), ry = pass.unproject_y(float(iy) + 0.5f, 1.f);
                                if (horizons) {
                                    const float ex = zt * rx - b.px[l], ey = zt * ry - b.py[l], ez = zt - b.pz[l];
                                    const float r2 = ex * ex + ey * ey + ez * ez;
                                    if (r2 <= d * d && ex * b.nx[l] + ey * b.ny[l] + ez * b.nz[l] > b.tau[l] && r2 > 0.f)
                                        horizon[l] = std::max(horizon[l], (ex * b.vx[l] + ey * b.vy[l] + ez * b.vz[l]) / std::sqrt(r2));
                                    continue;
                                }
                                float s0;
                                if (crossed[l] && hidden_ball_segment(b.px[l], b.py[l], b.pz[l], b.nx[l], b.ny[l], b.nz[l], b.tau[l], d, rx, ry, zt, s0) &&
                                    !(z2 && seen_by_second_layer(zt, z2[iy * w + ix], s0, sep))) {
                                    const float hx = s0 * rx - b.px[l], hy = s0 * ry - b.py[l], hz = s0 - b.pz[l];
                                    const float h2 = hx * hx + hy * hy + hz * hz;
                                    if (h2 > 0.f) hidden[l] = std::max(hidden[l], (hx * b.vx[l] + hy * b.vy[l] + hz * b.vz[l]) / std::sqrt(h2));
                                }
                            }
                        }
                    };
                    march(false);
                    int any_hidden = 0;
                    for (int l = 0; l < n; ++l) any_hidden |= !low[l] && hidden[l] != -2.f;
                    if (any_hidden) march(true);
                    for (int l = 0; l < n; ++l) low[l] |= hidden[l] > horizon[l] ? 1 : 0;  // (b)
                }
            for (int l = 0; l < n; ++l) out[i0 + l] = b.valid[l] && low[l] ? 0.f : 1.f;
        });
    });
}
}  // namespace obscura
