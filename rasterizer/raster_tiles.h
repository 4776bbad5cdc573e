#pragma once
// The rasterizer's two halves, exposed so that other passes can drive the tile loop themselves:
//   bin_triangles()              clip, snap, cull and bin every triangle into 64x64 tiles (once);
//   rasterize_triangle_in_tile() the edge-function loop over one tile, templated on what happens
//                                to a fragment after the depth test.
// The visibility-buffer path (rasterize_clip_space) instantiates the loop with a no-op functor,
// so it compiles to what it was before; forward shading (frame/) instantiates it with a functor
// that shades the fragment on the spot, in submission order within the tile.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "rasterizer/rasterizer.h"

namespace obscura {
namespace raster {
constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixelOne = int64_t(1) << kSubpixelBits;
constexpr int64_t kHalfPixel = kSubpixelOne / 2;

// A triangle ready for the tile loop: snapped vertices, 1/w and the barycentrics of the scene
// triangle at each vertex (identity unless the triangle came out of the clipper).
struct SetupTriangle {
    int64_t x[3], y[3];  // fixed point, screen space (y down)
    float inv_w[3];
    float b1[3], b2[3];
    uint32_t triangle;
    uint8_t back_facing;
    int px0, py0, px1, py1;  // inclusive pixel bounds of the pixel centres it may cover
};

struct Chunk {
    std::vector<SetupTriangle> triangles;
    std::vector<uint32_t> tile_begin;  // tiles+1 offsets into refs (counting sort by tile)
    std::vector<uint32_t> refs;        // indices into triangles, in submission order within a tile
    RasterStats stats;
};

// Every submitted triangle, set up and binned; chunks in submission order.
struct TriangleBins {
    int width = 0, height = 0;
    TileGrid grid;
    std::vector<Chunk> chunks;
    // Calls fn(const SetupTriangle&) for every triangle binned to `tile`, in submission order.
    template <class Fn> void for_each_in_tile(int tile, Fn&& fn) const {
        for (const Chunk& chunk : chunks)
            for (uint32_t k = chunk.tile_begin[size_t(tile)]; k < chunk.tile_begin[size_t(tile) + 1]; ++k)
                fn(chunk.triangles[chunk.refs[k]]);
    }
    void add_setup_stats(RasterStats& stats) const;  // triangles in/clipped/culled/dropped/drawn, tile references
};

// Clip, snap, cull and bin. `order` (may be null) is the submission order: the k-th triangle
// submitted is scene triangle order[k] (the transparent pass submits back to front); otherwise
// triangle k of `indices`. Triangles flagged in options.exclude are not submitted at all.
TriangleBins bin_triangles(const std::vector<ClipVertex>& vertices, const std::vector<uint32_t>& indices, int width,
                           int height, float znear, const RasterOptions& options, const std::vector<uint32_t>* order);

// Edge function of edge a->b at point p: (b.x-a.x)(p.y-a.y) - (b.y-a.y)(p.x-a.x) = A p.x + B p.y + C.
struct Edge {
    int64_t a, b, c;
    int64_t bias;  // 0 or 1: subtracted from c by the fill rule, added back for interpolation
};
inline Edge make_edge(int64_t ax, int64_t ay, int64_t bx, int64_t by) {
    int64_t dx = bx - ax, dy = by - ay;
    Edge e{-dy, dx, dy * ax - dx * ay, 0};
    // Top-left rule: a pixel centre exactly on an edge belongs to the triangle only if the edge is a
    // top edge (horizontal, interior below) or a left edge (interior to the right). With positive
    // inside and y down these are dy < 0, or dy == 0 and dx > 0. Others lose their zero by a bias.
    bool top_left = dy < 0 || (dy == 0 && dx > 0);
    if (!top_left) {
        e.c -= 1;
        e.bias = 1;
    }
    return e;
}

struct TileCounters { uint64_t fragments = 0, depth_passed = 0; };

// What the depth test does with a fragment.
enum class DepthTest {
    Write,    // 1/w greater than the stored one wins: write the visibility buffer, then call fn
    Visible,  // z-prepass's second pass: fn only for the fragment the visibility buffer holds
              // (same triangle; the buffer is read, never written), so each pixel is shaded once
    Test,     // transparency: fn when in front of the stored (opaque) depth; nothing is written
    Every,    // inspection: fn for every fragment that survives the alpha test; nothing is read or written
};

// A fragment after the depth test: pixel, flat index, 1/w and perspective-correct barycentrics.
struct Fragment {
    int x, y;
    size_t index;
    float inv_w, b1, b2;
    uint32_t triangle;
    uint8_t back_facing;
};
struct NoFragmentShader {
    void operator()(const Fragment&) const {}
};

template <DepthTest Mode, class OnFragment>
inline void rasterize_triangle_in_tile(const SetupTriangle& t, const TileRect& r, const RasterOptions& options,
                                       VisibilityBuffer& out, TileCounters& counters, OnFragment&& on_fragment) {
    int x0 = std::max(t.px0, r.x0), x1 = std::min(t.px1, r.x1 - 1);
    int y0 = std::max(t.py0, r.y0), y1 = std::min(t.py1, r.y1 - 1);
    if (x0 > x1 || y0 > y1) return;
    Edge e0 = make_edge(t.x[1], t.y[1], t.x[2], t.y[2]);  // opposite vertex 0
    Edge e1 = make_edge(t.x[2], t.y[2], t.x[0], t.y[0]);  // opposite vertex 1
    Edge e2 = make_edge(t.x[0], t.y[0], t.x[1], t.y[1]);  // opposite vertex 2
    // Screen-space barycentrics are E_i / area; fold 1/area into the per-vertex weights.
    int64_t area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
    double inv_area = 1.0 / double(area);
    const bool masked = options.masked && (*options.masked)[t.triangle] && options.alpha_test;
    const bool count = options.count_fragments && !out.fragments.empty();
    for (int y = y0; y <= y1; ++y) {
        int64_t py = int64_t(y) * kSubpixelOne + kHalfPixel;
        int64_t px = int64_t(x0) * kSubpixelOne + kHalfPixel;
        int64_t w0 = e0.a * px + e0.b * py + e0.c;
        int64_t w1 = e1.a * px + e1.b * py + e1.c;
        int64_t w2 = e2.a * px + e2.b * py + e2.c;
        const int64_t s0 = e0.a * kSubpixelOne, s1 = e1.a * kSubpixelOne, s2 = e2.a * kSubpixelOne;
        size_t row = size_t(y) * size_t(out.width);
        for (int x = x0; x <= x1; ++x, w0 += s0, w1 += s1, w2 += s2) {
            if ((w0 | w1 | w2) < 0) continue;
            size_t i = row + size_t(x);
            if constexpr (Mode == DepthTest::Visible) {
                // Only the visible triangle's fragment goes on; no other needs interpolating.
                if (out.triangle.data[i] != t.triangle) {
                    ++counters.fragments;
                    continue;
                }
            }
            // Interpolate with the unbiased edge values; l0 from the other two, so the weights sum to 1.
            float l1 = float(double(w1 + e1.bias) * inv_area);
            float l2 = float(double(w2 + e2.bias) * inv_area);
            float l0 = 1.0f - l1 - l2;
            float iw0 = l0 * t.inv_w[0], iw1 = l1 * t.inv_w[1], iw2 = l2 * t.inv_w[2];
            float inv_w = iw0 + iw1 + iw2;
            float pc = 1.0f / inv_w;
            float b1 = (iw0 * t.b1[0] + iw1 * t.b1[1] + iw2 * t.b1[2]) * pc;
            float b2 = (iw0 * t.b2[0] + iw1 * t.b2[1] + iw2 * t.b2[2]) * pc;
            if (masked && !options.alpha_test(t.triangle, b1, b2)) {
                if (count) ++out.fragments.data[i];
                ++counters.fragments;
                continue;
            }
            if (count) ++out.fragments.data[i];
            ++counters.fragments;
            if constexpr (Mode == DepthTest::Write) {
                if (inv_w > out.inv_w.data[i]) {
                    out.inv_w.data[i] = inv_w;
                    out.triangle.data[i] = t.triangle;
                    out.b1.data[i] = b1;
                    out.b2.data[i] = b2;
                    out.back_facing.data[i] = t.back_facing;
                    ++counters.depth_passed;
                    on_fragment(Fragment{x, y, i, inv_w, b1, b2, t.triangle, t.back_facing});
                }
            } else if constexpr (Mode == DepthTest::Visible) {
                ++counters.depth_passed;
                on_fragment(Fragment{x, y, i, inv_w, b1, b2, t.triangle, t.back_facing});
            } else if constexpr (Mode == DepthTest::Every) {
                on_fragment(Fragment{x, y, i, inv_w, b1, b2, t.triangle, t.back_facing});
            } else {
                if (inv_w > out.inv_w.data[i]) {
                    ++counters.depth_passed;
                    on_fragment(Fragment{x, y, i, inv_w, b1, b2, t.triangle, t.back_facing});
                }
            }
        }
    }
}
}  // namespace raster
}  // namespace obscura
