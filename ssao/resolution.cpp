// Lower-resolution screen-space AO (--ao-resolution half|quarter): the game trade of running the
// estimator on a quarter or a sixteenth of the pixels, then upsampling its result with the full
// depth and normals as the guide.
//
// Sizes. The low planes are ceil(w / k) x ceil(h / k) and are seen through a View of that size
// with the frame's eye, axes and field of view (low_resolution_view): low pixel X spans the full
// columns [X w / lw, (X + 1) w / lw), exactly k of them when k divides w. pixels_per_unit scales
// with the height by itself, so the estimator's screen radius in low pixels is the world radius's.
//
// Downsampling. Each low pixel takes one real surface sample of its footprint: the covered full
// pixel nearest the camera (first in row order on ties). Nearest, not the checkerboard of nearest
// and farthest some games use, because the estimator then sees every silhouette whole, and it never
// mixes two surfaces into a depth neither has (an average would).
// Its depth is then moved along that sample's own tangent plane to the low pixel's centre: the
// estimators reconstruct a pixel's point at its centre, and without the move the reconstructed
// points of a tilted plane form another plane, tilted against its normals, on which gtao and the
// others read false occlusion. The move is refused (the sample's own depth is kept) when it would
// more than halve or double the depth, i.e. at grazing incidence.
//
// Blur. compute_screen_space_ao's own depth-aware blur runs at the low resolution, before the
// upsampling: its 5 x 5 taps remove the 4 x 4 noise tile of the low pixels exactly, which a blur
// at the full resolution (period 4k pixels) would not.
//
// Upsampling: joint bilateral upsampling (Kopf, Cohen, Lischinski, Uyttendaele, "Joint Bilateral
// Upsampling", SIGGRAPH 2007) with the 2 x 2 bilinear footprint games use: per full pixel, the
// four low pixels around its centre, each weighted by bilinear x depth x normal similarity. The
// depth term is the blur's tangent-plane test (ssao/blur.cpp): how far the full pixel's surface
// point lies from the tap's tangent plane, against tau = 0.1 d + 2 low pixel footprints, so a plane
// seen at a slant keeps its weights and a step deeper than tau gets none. The normal term is the
// blur's max(0, N . N_tap)^4. When every weight vanishes (a pixel whose surface none of its taps
// kept: a sliver thinner than a block, or the far side of a step next to a block that took the near
// side), the low pixel nearest in depth among the 3 x 3 around its own is copied. The sum is formed as
// v_ref + sum w (v - v_ref) / sum w about the heaviest tap, so a constant comes out bit for bit
// and a tap of weight 0 changes nothing, and it is kept within the taps' range against rounding.
//
// Every pixel of both passes is a pure function of its inputs, computed in a fixed order per
// pixel, so any tile order and thread count give the same bits.
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/check.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"
#include "ssao/ssao.h"

namespace obscura {
namespace {
// starts[X] .. starts[X + 1]: the full columns (or rows) whose centre falls in low pixel X,
// X = floor((2x + 1) lw / (2 w)) in integers. lw <= w, so every low pixel gets at least one.
std::vector<int> footprint_starts(int full, int low) {
    std::vector<int> starts(size_t(low) + 1, full);
    int next = 0;
    for (int x = 0; x < full; ++x) {
        const int X = int((2 * int64_t(x) + 1) * int64_t(low) / (2 * int64_t(full)));
        while (next <= X) starts[size_t(next++)] = x;
    }
    return starts;
}

bool covered_depth(float z, float bg) { return z < bg && z > 0.f; }

void size_plane(Plane<float>& p, int w, int h) {
    if (p.width != w || p.height != h || p.data.size() != size_t(w) * size_t(h)) p.resize(w, h);
}
}  // namespace

int parse_ao_resolution(const std::string& name) {
    if (name == "full") return 1;
    if (name == "half") return 2;
    if (name == "quarter") return 4;
    throw Error("unknown AO resolution '" + name + "' (valid: full, half, quarter)");
}

const char* ao_resolution_name(int k) { return k == 2 ? "half" : k == 4 ? "quarter" : "full"; }

View low_resolution_view(const View& full, int k) {
    View v = full;
    v.width = (full.width + k - 1) / k;
    v.height = (full.height + k - 1) / k;
    return v;
}

void downsample_for_ao(const View& full_view, const GBuffer& full, const AoInputs& ssdo, bool ssdo_planes, int k,
                       AoLowResolution& low) {
    OBSCURA_CHECK(low.gb != nullptr && k >= 1);
    low.view = low_resolution_view(full_view, k);
    const int w = full.width, lw = low.view.width, lh = low.view.height;
    GBuffer& lg = *low.gb;
    lg.width = lw;
    lg.height = lh;
    lg.background_depth = full.background_depth;
    size_plane(lg.depth, lw, lh);
    const bool albedo = ssdo_planes && full.albedo[0].data.size() == full.depth.data.size();
    const bool direct = ssdo_planes && ssdo.direct_radiance[0] && ssdo.direct_radiance[0]->data.size() == full.depth.data.size();
    for (int c = 0; c < 3; ++c) {
        size_plane(lg.normal[c], lw, lh);
        if (albedo) size_plane(lg.albedo[c], lw, lh); else lg.albedo[c] = Plane<float>();
        if (direct) size_plane(low.direct[c], lw, lh); else low.direct[c] = Plane<float>();
    }
    const std::vector<int> cols = footprint_starts(w, lw), rows = footprint_starts(full.height, lh);
    const float bg = full.background_depth;
    const View& fv = full_view;
    const View& lv = low.view;
    parallel_for_tiles(TileGrid(lw, lh), [&](const TileRect& r, int) {
        for (int Y = r.y0; Y < r.y1; ++Y)
            for (int X = r.x0; X < r.x1; ++X) {
                int best = -1, bx = 0, by = 0;
                float zbest = bg;
                for (int y = rows[size_t(Y)]; y < rows[size_t(Y) + 1]; ++y)
                    for (int x = cols[size_t(X)]; x < cols[size_t(X) + 1]; ++x) {
                        const int i = y * w + x;
                        const float z = full.depth.data[size_t(i)];
                        if (covered_depth(z, bg) && z < zbest) { zbest = z; best = i; bx = x; by = y; }
                    }
                const size_t o = size_t(Y) * size_t(lw) + size_t(X);
                if (best < 0) {
                    lg.depth.data[o] = bg;
                    for (int c = 0; c < 3; ++c) {
                        lg.normal[c].data[o] = 0.f;
                        if (albedo) lg.albedo[c].data[o] = 0.f;
                        if (direct) low.direct[c].data[o] = 0.f;
                    }
                    continue;
                }
                const vec3 n(full.normal[0].data[size_t(best)], full.normal[1].data[size_t(best)], full.normal[2].data[size_t(best)]);
                // The sample's tangent plane nv . q = nv . p in view space, met by the low centre's ray.
                const dvec3 nv(glm::dot(n, fv.right), glm::dot(n, fv.up), glm::dot(n, fv.forward));
                const dvec3 p(fv.unproject(float(bx) + 0.5f, float(by) + 0.5f, zbest));
                const dvec3 ray(lv.unproject(float(X) + 0.5f, float(Y) + 0.5f, 1.0f));
                const double t = glm::dot(nv, p) / glm::dot(nv, ray);
                const bool move = std::isfinite(t) && t >= 0.5 * double(zbest) && t <= 2.0 * double(zbest) && t < double(bg);
                lg.depth.data[o] = move ? float(t) : zbest;
                for (int c = 0; c < 3; ++c) {
                    lg.normal[c].data[o] = n[c];
                    if (albedo) lg.albedo[c].data[o] = full.albedo[c].data[size_t(best)];
                    if (direct) low.direct[c].data[o] = ssdo.direct_radiance[c]->data[size_t(best)];
                }
            }
    });
}

void upsample_ao_planes(const View& full_view, const GBuffer& full, const View& low_view, const GBuffer& low, float radius,
                        const Plane<float>* const* src, Plane<float>* const* dst, int count) {
    const int w = full.width, h = full.height, lw = low.width, lh = low.height;
    OBSCURA_CHECK(lw == low_view.width && lh == low_view.height && lw >= 1 && lh >= 1 && count >= 1 && count <= 8);
    for (int c = 0; c < count; ++c) {
        OBSCURA_CHECK(src[c]->width == lw && src[c]->height == lh);
        size_plane(*dst[c], w, h);
    }
    const float bg = full.background_depth, lbg = low.background_depth;
    const float d = std::isfinite(radius) && radius > 0.f ? radius : 0.f;
    const float footprint = 1.0f / low_view.pixels_per_unit(1.0f);  // world units per low pixel at depth 1
    const float sx = float(lw) / float(w), sy = float(lh) / float(h);
    // Per low pixel, once: its view-space unit normal, the offset of its tangent plane (nv . q =
    // offset) and 1 / tau; 1 / tau = 0 marks the background (the tap then weighs nothing).
    // The raw normal rides along (kWx..kWz) so a tap is one 32-byte record.
    enum { kNx, kNy, kNz, kOffset, kInvTau, kWx, kWy, kWz, kTapFields };
    thread_local std::vector<float> taps;  // filled by the workers below through tp, then read
    taps.resize(size_t(lw) * size_t(lh) * kTapFields);
    float* const tp = taps.data();
    parallel_for_tiles(TileGrid(lw, lh), [&](const TileRect& r, int) {
        for (int Y = r.y0; Y < r.y1; ++Y)
            for (int X = r.x0; X < r.x1; ++X) {
                const size_t o = size_t(Y) * size_t(lw) + size_t(X);
                float* t = tp + o * kTapFields;
                const float zl = low.depth.data[o];
                const vec3 nl(low.normal[0].data[o], low.normal[1].data[o], low.normal[2].data[o]);
                const vec3 nv = safe_normalize(vec3(glm::dot(nl, low_view.right), glm::dot(nl, low_view.up), glm::dot(nl, low_view.forward)),
                                               vec3(0.f));
                const bool fg = covered_depth(zl, lbg);
                const vec3 pl = low_view.unproject(float(X) + 0.5f, float(Y) + 0.5f, fg ? zl : 1.f);
                t[kNx] = nv.x; t[kNy] = nv.y; t[kNz] = nv.z;
                t[kOffset] = glm::dot(nv, pl);
                t[kInvTau] = fg ? 1.0f / (0.1f * d + 2.0f * footprint * zl) : 0.f;
                t[kWx] = nl.x; t[kWy] = nl.y; t[kWz] = nl.z;
            }
    });
    // Per full column and row, once: the ray's slope (View::unproject at depth 1, whose product
    // with z is unproject's own last multiplication, so the bits are unproject's), the first tap
    // and the bilinear fraction.
    thread_local std::vector<float> col_ray, row_ray, col_frac, row_frac;
    thread_local std::vector<int> col_tap, row_tap;
    col_ray.resize(size_t(w)); col_frac.resize(size_t(w)); col_tap.resize(size_t(w));
    row_ray.resize(size_t(h)); row_frac.resize(size_t(h)); row_tap.resize(size_t(h));
    for (int x = 0; x < w; ++x) {
        col_ray[size_t(x)] = (float(x) + 0.5f) / float(full_view.width) * 2.0f - 1.0f;
        col_ray[size_t(x)] *= full_view.tan_half_x;
        const float u = (float(x) + 0.5f) * sx - 0.5f, fu = std::floor(u);
        col_tap[size_t(x)] = int(fu);
        col_frac[size_t(x)] = u - fu;
    }
    for (int y = 0; y < h; ++y) {
        row_ray[size_t(y)] = 1.0f - (float(y) + 0.5f) / float(full_view.height) * 2.0f;
        row_ray[size_t(y)] *= full_view.tan_half_y;
        const float v = (float(y) + 0.5f) * sy - 0.5f, fv = std::floor(v);
        row_tap[size_t(y)] = int(fv);
        row_frac[size_t(y)] = v - fv;
    }
    // Pointers, not the thread_local names: inside the workers' lambda those would be the workers' own.
    const float *cray = col_ray.data(), *rray = row_ray.data(), *cfrac = col_frac.data(), *rfrac = row_frac.data();
    const int *ctap = col_tap.data(), *rtap = row_tap.data();
    parallel_for_tiles(TileGrid(w, h), [&](const TileRect& r, int) {
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                const size_t i = size_t(y) * size_t(w) + size_t(x);
                const float z = full.depth.data[i];
                if (!covered_depth(z, bg)) {
                    for (int c = 0; c < count; ++c) dst[c]->data[i] = 0.f;
                    continue;
                }
                const vec3 p(cray[x] * z, rray[y] * z, z);  // perspective only, as every screen-space method
                const vec3 n(full.normal[0].data[i], full.normal[1].data[i], full.normal[2].data[i]);
                const float ax = cfrac[x], ay = rfrac[y];
                const int X0 = ctap[x], Y0 = rtap[y];
                size_t tap[4];
                float wt[4];
                for (int j = 0; j < 4; ++j) {
                    const int X = std::clamp(X0 + (j & 1), 0, lw - 1), Y = std::clamp(Y0 + (j >> 1), 0, lh - 1);
                    const size_t o = size_t(Y) * size_t(lw) + size_t(X);
                    tap[j] = o;
                    const float* t = tp + o * kTapFields;
                    const float plane = std::abs(t[kNx] * p.x + t[kNy] * p.y + t[kNz] * p.z - t[kOffset]);
                    const float wz = std::clamp(1.0f - plane * t[kInvTau], 0.0f, 1.0f);
                    float dn = std::max(0.0f, n.x * t[kWx] + n.y * t[kWy] + n.z * t[kWz]);
                    dn = dn * dn;
                    const float bil = ((j & 1) ? ax : 1.0f - ax) * ((j >> 1) ? ay : 1.0f - ay);
                    const float wj = t[kInvTau] > 0.f ? bil * wz * dn * dn : 0.f;
                    wt[j] = wj > 0.f ? wj : 0.f;  // NaN -> 0
                }
                int ref = -1;
                float wsum = 0.f;
                for (int j = 0; j < 4; ++j) {
                    wsum += wt[j];
                    if (wt[j] > 0.f && (ref < 0 || wt[j] > wt[ref])) ref = j;
                }
                if (ref < 0) {
                    // No weight: the covered low pixel nearest in depth among the 3 x 3 around the
                    // pixel's own (the 2 x 2 taps can all lie on the far side of a step the nearest
                    // rule moved into the pixel's own block; the neighbour beyond is then the match).
                    const int OX = int((2 * int64_t(x) + 1) * int64_t(lw) / (2 * int64_t(w)));
                    const int OY = int((2 * int64_t(y) + 1) * int64_t(lh) / (2 * int64_t(h)));
                    size_t best = 0;
                    float best_dz = 0.f;
                    bool found = false;
                    for (int Y = std::max(OY - 1, 0); Y <= std::min(OY + 1, lh - 1); ++Y)
                        for (int X = std::max(OX - 1, 0); X <= std::min(OX + 1, lw - 1); ++X) {
                            const size_t o = size_t(Y) * size_t(lw) + size_t(X);
                            const float zl = low.depth.data[o];
                            if (!covered_depth(zl, lbg)) continue;
                            const float e = std::abs(zl - z);
                            if (!found || e < best_dz) { best = o; best_dz = e; found = true; }
                        }
                    for (int c = 0; c < count; ++c) dst[c]->data[i] = found ? src[c]->data[best] : 0.f;
                    continue;
                }
                for (int c = 0; c < count; ++c) {
                    const float* s = src[c]->data.data();
                    const float vref = s[tap[ref]];
                    float acc = 0.f, lo = vref, hi = vref;
                    for (int j = 0; j < 4; ++j) {
                        if (wt[j] <= 0.f) continue;
                        const float vj = s[tap[j]];
                        acc += wt[j] * (vj - vref);
                        lo = std::min(lo, vj);
                        hi = std::max(hi, vj);
                    }
                    const float out = vref + acc / wsum;
                    dst[c]->data[i] = std::isfinite(out) ? std::clamp(out, lo, hi) : vref;
                }
            }
    });
}

}  // namespace obscura
