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
#include <cstring>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "core/parallel.h"
#include "core/simd.h"
#include "rasterizer/rasterizer.h"

namespace obscura {
namespace raster {
constexpr int kSubpixelBits = 8;
constexpr int64_t kSubpixelOne = int64_t(1) << kSubpixelBits;
constexpr int64_t kHalfPixel = kSubpixelOne / 2;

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

// A triangle ready for the tile loop: snapped vertices, 1/w and the barycentrics of the scene
// triangle at each vertex (identity unless the triangle came out of the clipper). Kept small
// (it is written once per triangle per frame); the edge functions are set up per tile from it.
struct SetupTriangle {
    int64_t x[3], y[3];  // fixed point, screen space (y down)
    // Perspective: 1/w of each vertex. Orthographic: each vertex's view depth z, which is affine
    // on screen (w = 1); the tile loop interpolates z with the screen-space barycentrics and
    // keeps 1/z as the fragment's "1/w", so the depth test and every reader of the visibility
    // buffer (depth = 1/(1/w)) stay as they are.
    float inv_w[3];
    float b1[3], b2[3];
    uint32_t triangle;
    uint8_t back_facing;
    bool orthographic;
    bool exact_in_double;    // every edge value the 8-wide loop forms is an integer below 2^52 (see setup)
    // Unclipped triangles: the vertex whose b1 (b2) is 1, the others' being 0; -1 after clipping.
    int8_t b1_vertex, b2_vertex;
    // Clipped triangles (b1_vertex < 0): the screen-space weights of vertices 1 and 2 as planes over
    // the pixel centre (in pixels), l_k = l_dx[k] px + l_dy[k] py + l_c[k], from the clipped
    // vertices' unsnapped positions. A vertex the clipper puts on the near plane lands far off
    // screen, where snapping moves it by up to 1/512 pixel; its 1/w, large, amplified that into
    // the barycentrics (3.6e-4). From these planes they meet unclipped triangles' 2e-4 (coverage
    // and 1/w still come from the snapped edge functions).
    double l_dx[2], l_dy[2], l_c[2];
    int px0, py0, px1, py1;  // inclusive pixel bounds of the pixel centres it may cover
};

// The edge functions of a set-up triangle (edge k opposite vertex k, E_k >= 0 inside) and 1/area.
struct TriangleEdges {
    Edge e[3];
    double inv_area;  // screen-space barycentric k = unbiased E_k / area
};
inline TriangleEdges triangle_edges(const SetupTriangle& t) {
    TriangleEdges te;
    te.e[0] = make_edge(t.x[1], t.y[1], t.x[2], t.y[2]);
    te.e[1] = make_edge(t.x[2], t.y[2], t.x[0], t.y[0]);
    te.e[2] = make_edge(t.x[0], t.y[0], t.x[1], t.y[1]);
    int64_t area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
    te.inv_area = 1.0 / double(area);
    return te;
}

struct Chunk {
    std::vector<SetupTriangle> triangles;
    std::vector<uint32_t> tile_begin;  // tiles+1 offsets into refs (counting sort by tile)
    std::vector<uint32_t> refs;        // indices into triangles, in submission order within a tile
    std::vector<uint32_t> cursor;      // the counting sort's write positions (kept for its storage)
    RasterStats stats;
};

struct ScreenVertex { int64_t x, y; float inv_w; };  // snapped, fixed point

// std::allocator, except that resize() default-initialises (leaves trivial elements unwritten):
// per-vertex scratch is then first written, and its pages first touched, by the parallel loop
// that fills it, not zero-filled by one thread before it (hundreds of MB at 10 M triangles).
template <class T>
struct DefaultInitAllocator : std::allocator<T> {
    template <class U> struct rebind { using other = DefaultInitAllocator<U>; };
    DefaultInitAllocator() = default;
    template <class U> DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    template <class U> void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) { ::new (static_cast<void*>(p)) U; }
    template <class U, class... A> void construct(U* p, A&&... a) { ::new (static_cast<void*>(p)) U(std::forward<A>(a)...); }
};
template <class T> using ScratchVector = std::vector<T, DefaultInitAllocator<T>>;

// Every submitted triangle, set up and binned; chunks in submission order. Binning again into the
// same TriangleBins (the next frame) reuses every vector's storage: no allocation once warm.
struct TriangleBins {
    int width = 0, height = 0;
    TileGrid grid;
    std::vector<Chunk> chunks;
    ScratchVector<uint32_t> outcodes;     // per vertex, scratch of bin_triangles
    ScratchVector<ScreenVertex> screen;   // per vertex, scratch of bin_triangles (set where the outcode is 0)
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
void bin_triangles(const std::vector<ClipVertex>& vertices, const std::vector<uint32_t>& indices, int width, int height,
                   float znear, const RasterOptions& options, const std::vector<uint32_t>* order, TriangleBins& bins);
TriangleBins bin_triangles(const std::vector<ClipVertex>& vertices, const std::vector<uint32_t>& indices, int width,
                           int height, float znear, const RasterOptions& options, const std::vector<uint32_t>* order);
}  // namespace raster

// What a rasterizing pass keeps from one frame to the next so that a warm frame allocates
// nothing: the clip-space vertices and the bins (rasterize_scene, the forward passes).
struct RasterScratch {
    std::vector<ClipVertex> clip;
    raster::TriangleBins bins;
};
namespace raster {

struct TileCounters { uint64_t fragments = 0, depth_passed = 0; };

// What the depth test does with a fragment.
enum class DepthTest {
    Write,    // 1/w greater than the stored one wins: write the visibility buffer, then call fn
    Visible,  // z-prepass's second pass: fn only for the fragment the visibility buffer holds
              // (same triangle; the buffer is read, never written), so each pixel is shaded once
    Test,     // transparency: fn when in front of the stored (opaque) depth; nothing is written
    Every,    // inspection: fn for every fragment that survives the alpha test; nothing is read or written
    Behind,   // second depth layer: as Write, but only fragments with 1/w <= options.layer_bound at the pixel
              // (at least the separation behind the first layer); scalar loop only
};

// A fragment after the depth test: pixel, flat index, 1/w and perspective-correct barycentrics.
struct Fragment {
    int x, y;
    size_t index;  // of the pixel in the loop's VisibilityBuffer (the screen's, unless tile-local)
    float inv_w, b1, b2;
    uint32_t triangle;
    uint8_t back_facing;
};
struct NoFragmentShader {
    void operator()(const Fragment&) const {}
};

// The perspective-correct barycentrics of a clipped triangle at the centre of pixel (x, y), in
// double from the unsnapped weight planes (see SetupTriangle); both tile loops call this, so they
// agree to the bit.
inline void clipped_barycentrics(const SetupTriangle& t, int x, int y, float& b1, float& b2) {
    const double px = double(x) + 0.5, py = double(y) + 0.5;
    const double l1 = t.l_dx[0] * px + t.l_dy[0] * py + t.l_c[0];
    const double l2 = t.l_dx[1] * px + t.l_dy[1] * py + t.l_c[1];
    const double iw0 = (1.0 - l1 - l2) * double(t.inv_w[0]), iw1 = l1 * double(t.inv_w[1]), iw2 = l2 * double(t.inv_w[2]);
    const double pc = 1.0 / (iw0 + iw1 + iw2);
    b1 = float((iw0 * double(t.b1[0]) + iw1 * double(t.b1[1]) + iw2 * double(t.b1[2])) * pc);
    b2 = float((iw0 * double(t.b2[0]) + iw1 * double(t.b2[1]) + iw2 * double(t.b2[2])) * pc);
}

// The rows x0..x1, y0..y1 of one triangle in one tile, one pixel at a time with 64-bit edge
// functions: the reference the 8-wide loop below reproduces bit for bit, and the path for what
// that loop does not take (alpha-tested triangles, tiles narrower than 8 pixels, coordinates
// too large for exact double edge functions).
template <DepthTest Mode, bool Orthographic = false, class OnFragment>
inline void rasterize_rows_scalar(const SetupTriangle& t, const TriangleEdges& te, int x0, int x1, int y0, int y1,
                                  const RasterOptions& options, VisibilityBuffer& out, TileCounters& counters,
                                  OnFragment&& on_fragment) {
    const Edge &e0 = te.e[0], &e1 = te.e[1], &e2 = te.e[2];
    const double inv_area = te.inv_area;
    const bool masked = options.masked && (*options.masked)[t.triangle] && options.alpha_test;
    const bool count = options.count_fragments && !out.fragments.empty();
    for (int y = y0; y <= y1; ++y) {
        int64_t py = int64_t(y) * kSubpixelOne + kHalfPixel;
        int64_t px = int64_t(x0) * kSubpixelOne + kHalfPixel;
        int64_t w0 = e0.a * px + e0.b * py + e0.c;
        int64_t w1 = e1.a * px + e1.b * py + e1.c;
        int64_t w2 = e2.a * px + e2.b * py + e2.c;
        const int64_t s0 = e0.a * kSubpixelOne, s1 = e1.a * kSubpixelOne, s2 = e2.a * kSubpixelOne;
        size_t row = out.row_index(y);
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
            float b1, b2;
            if constexpr (Orthographic) {
                // iw sums to the view depth z (affine on screen); the barycentrics are the
                // screen-space ones. z > 0 past the near plane, so 1/z orders fragments as z does.
                inv_w = 1.0f / inv_w;
                b1 = l0 * t.b1[0] + l1 * t.b1[1] + l2 * t.b1[2];
                b2 = l0 * t.b2[0] + l1 * t.b2[1] + l2 * t.b2[2];
            } else if (t.b1_vertex < 0) {
                clipped_barycentrics(t, x, y, b1, b2);
            } else {
                float pc = 1.0f / inv_w;
                b1 = (iw0 * t.b1[0] + iw1 * t.b1[1] + iw2 * t.b1[2]) * pc;
                b2 = (iw0 * t.b2[0] + iw1 * t.b2[1] + iw2 * t.b2[2]) * pc;
            }
            if (masked && !options.alpha_test(t.triangle, b1, b2)) {
                if (count) ++out.fragments.data[i];
                ++counters.fragments;
                continue;
            }
            if (count) ++out.fragments.data[i];
            ++counters.fragments;
            if constexpr (Mode == DepthTest::Write || Mode == DepthTest::Behind) {
                bool wins = inv_w > out.inv_w.data[i];
                if constexpr (Mode == DepthTest::Behind) wins = wins && inv_w <= options.layer_bound->data[i];
                if (wins) {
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

// The same rows, 8 pixels of a row at a time (core/simd.h's lanes), for any depth test mode;
// the arithmetic of every lane is the scalar loop's, operation for operation (no FMA, same
// order), so both give the same bits. Edge functions are evaluated in double: with |coordinates| < 2^24 (checked at
// setup) every value is an integer below 2^51 in magnitude, so double holds each exactly and
// the coverage test is the integer one. Needs a tile at least 8 pixels wide: the 8 lanes are
// shifted left to stay inside the tile, so whole-vector loads and stores touch only pixels this
// tile's task owns; lanes outside the triangle's span in the row are masked.
template <DepthTest Mode, class OnFragment>
inline void rasterize_rows_simd(const SetupTriangle& t, const TriangleEdges& te, const TileRect& r, int x0, int x1, int y0, int y1,
                                const RasterOptions& options, VisibilityBuffer& out, TileCounters& counters,
                                OnFragment&& on_fragment) {
    using simd::d4;
    using simd::f8;
    using simd::i8;
    using simd::m8;
    constexpr bool kCallsBack = !std::is_same_v<std::decay_t<OnFragment>, NoFragmentShader>;
    const bool count = options.count_fragments && !out.fragments.empty();
    // Counted in registers, not through `counters`: the compiler must assume the vector stores
    // into the planes may alias it, which kept a load and a store of it in every block.
    uint64_t fragments = 0, depth_passed = 0;
    // E at lane k is E at the vector's first pixel centre plus a * 256 k (exact: |a| < 2^25).
    const d4 lane_lo = {0, 256, 512, 768}, lane_hi = {1024, 1280, 1536, 1792};
    d4 step_lo[3], step_hi[3];
    for (int k = 0; k < 3; ++k) {
        const d4 a = simd::splat_d(double(te.e[k].a));
        step_lo[k] = a * lane_lo;
        step_hi[k] = a * lane_hi;
    }
    const d4 bias1 = simd::splat_d(double(te.e[1].bias)), bias2 = simd::splat_d(double(te.e[2].bias));
    const d4 inv_area = simd::splat_d(te.inv_area);
    const f8 vw0 = simd::splat(t.inv_w[0]), vw1 = simd::splat(t.inv_w[1]), vw2 = simd::splat(t.inv_w[2]);
    const bool identity = t.b1_vertex >= 0;
    const i8 triangle = simd::splat_i(int32_t(t.triangle));
    const uint64_t back_facing_bytes = uint64_t(t.back_facing) * 0x0101010101010101ull;
    // E at the centre of pixel (x0, y), stepped by b * 256 per row: exact integers in double.
    double e_row[3], e_dy[3];
    {
        const int64_t px = int64_t(x0) * kSubpixelOne + kHalfPixel, py = int64_t(y0) * kSubpixelOne + kHalfPixel;
        for (int k = 0; k < 3; ++k) {
            e_row[k] = double(te.e[k].a * px + te.e[k].b * py + te.e[k].c);
            e_dy[k] = double(te.e[k].b * kSubpixelOne);
        }
    }
    for (int y = y0; y <= y1; ++y, e_row[0] += e_dy[0], e_row[1] += e_dy[1], e_row[2] += e_dy[2]) {
        const size_t row = out.row_index(y);
        for (int xs = x0; xs <= x1; xs += 8) {
            const int xv = std::min(xs, r.x1 - 8);  // first pixel of the vector, inside the tile
            const int first_lane = xs - xv, last_lane = std::min(xs + 7, x1) - xv;
            const uint32_t span = (2u << last_lane) - (1u << first_lane);
            d4 e_lo[3], e_hi[3];
            for (int k = 0; k < 3; ++k) {
                // E at (xv, y): |a (xv - x0) 256| is at most the bound on E itself (see setup).
                const d4 e = simd::splat_d(e_row[k] + double(te.e[k].a * int64_t(xv - x0) * kSubpixelOne));
                e_lo[k] = e + step_lo[k];
                e_hi[k] = e + step_hi[k];
            }
            // Outside where any edge value is negative: the OR of the sign bits. Exact integer sums
            // never produce -0 (x + (-x) is +0 in round-to-nearest), so a sign bit means E < 0.
            const uint32_t outside = simd::sign_bits(simd::bit_or(simd::bit_or(e_lo[0], e_lo[1]), e_lo[2])) |
                                     simd::sign_bits(simd::bit_or(simd::bit_or(e_hi[0], e_hi[1]), e_hi[2])) << 4;
            const uint32_t cover = span & ~outside;
            if (!cover) continue;
            const size_t i0 = row + size_t(xv);
            uint32_t pass = cover;
            if constexpr (Mode == DepthTest::Visible) {
                pass &= simd::movemask(simd::load(&out.triangle.data[i0]) == triangle);
                fragments += uint64_t(__builtin_popcount(cover));
                if (!pass) continue;
            }
            // Interpolate with the unbiased edge values; l0 from the other two, so the weights sum to 1.
            const f8 l1 = simd::narrow((e_lo[1] + bias1) * inv_area, (e_hi[1] + bias1) * inv_area);
            const f8 l2 = simd::narrow((e_lo[2] + bias2) * inv_area, (e_hi[2] + bias2) * inv_area);
            const f8 l0 = 1.0f - l1 - l2;
            const f8 iw0 = l0 * vw0, iw1 = l1 * vw1, iw2 = l2 * vw2;
            const f8 inv_w = iw0 + iw1 + iw2;
            f8 stored_inv_w = simd::splat(0.0f);
            if constexpr (Mode == DepthTest::Write || Mode == DepthTest::Test) {
                stored_inv_w = simd::load(&out.inv_w.data[i0]);
                pass &= simd::movemask(inv_w > stored_inv_w);
            }
            if constexpr (Mode != DepthTest::Visible) fragments += uint64_t(__builtin_popcount(cover));
            if (count) {  // the Visible mode counts only the visible triangle's fragments, as the scalar loop
                uint32_t* f = &out.fragments.data[i0];
                // A mask lane is -1 where true: subtracting it counts one.
                simd::store(f, simd::load(f) - simd::lane_mask(Mode == DepthTest::Visible ? pass : cover));
            }
            if (!pass) continue;
            const f8 pc = 1.0f / inv_w;
            f8 b1, b2;
            if (identity) {
                // (iw0 B0 + iw1 B1) + iw2 B2 with one B 1 and two 0 is that one iw, bit for bit: at a
                // covered pixel l1, l2 >= +0 and l0, a difference, is never -0, and 1/w > 0, so iw1,
                // iw2 >= +0 and iw0 != -0; the zero products are then +0 (or -0 from a negative
                // iw0), and adding them to the chosen iw (or to each other) leaves it unchanged.
                const f8 iw[3] = {iw0, iw1, iw2};
                b1 = iw[t.b1_vertex] * pc;
                b2 = iw[t.b2_vertex] * pc;
            } else {
                // Clipped: lane by lane through the scalar loop's function (clipped triangles are few).
                alignas(32) float lb1[8] = {}, lb2[8] = {};
                for (int k = 0; k < 8; ++k)
                    if (pass & (1u << k)) clipped_barycentrics(t, xv + k, y, lb1[k], lb2[k]);
                b1 = simd::load(lb1);
                b2 = simd::load(lb2);
            }
            if constexpr (Mode == DepthTest::Write) {
                const m8 m = simd::lane_mask(pass);
                simd::store(&out.inv_w.data[i0], simd::select(m, inv_w, stored_inv_w));
                float* b1p = &out.b1.data[i0];
                float* b2p = &out.b2.data[i0];
                simd::store(b1p, simd::select(m, b1, simd::load(b1p)));
                simd::store(b2p, simd::select(m, b2, simd::load(b2p)));
                uint32_t* tp = &out.triangle.data[i0];
                simd::store(tp, simd::select(m, triangle, simd::load(tp)));
                // back_facing: the 8 bytes blended with a byte mask spread from the lane bits.
                const uint64_t byte_mask = simd::byte_lane_mask(pass);
                uint64_t bytes;
                std::memcpy(&bytes, &out.back_facing.data[i0], 8);
                bytes = (bytes & ~byte_mask) | (back_facing_bytes & byte_mask);
                std::memcpy(&out.back_facing.data[i0], &bytes, 8);
            }
            if constexpr (Mode != DepthTest::Every) depth_passed += uint64_t(__builtin_popcount(pass));
            if constexpr (kCallsBack) {
                alignas(32) float lane_inv_w[8], lane_b1[8], lane_b2[8];
                simd::store(lane_inv_w, inv_w);
                simd::store(lane_b1, b1);
                simd::store(lane_b2, b2);
                for (uint32_t bits = pass; bits; bits &= bits - 1) {  // in x order, as the scalar loop
                    const int k = __builtin_ctz(bits);
                    on_fragment(Fragment{xv + k, y, i0 + size_t(k), lane_inv_w[k], lane_b1[k], lane_b2[k], t.triangle,
                                         t.back_facing});
                }
            }
        }
    }
    counters.fragments += fragments;
    counters.depth_passed += depth_passed;
}

template <DepthTest Mode, class OnFragment>
inline void rasterize_triangle_in_tile(const SetupTriangle& t, const TileRect& r, const RasterOptions& options,
                                       VisibilityBuffer& out, TileCounters& counters, OnFragment&& on_fragment) {
    int x0 = std::max(t.px0, r.x0), x1 = std::min(t.px1, r.x1 - 1);
    int y0 = std::max(t.py0, r.y0), y1 = std::min(t.py1, r.y1 - 1);
    if (x0 > x1 || y0 > y1) return;
    const bool masked = options.masked && (*options.masked)[t.triangle] && options.alpha_test;
    const TriangleEdges edges = triangle_edges(t);
    if (t.orthographic) {  // one pixel at a time: the 8-wide loop is perspective's
        rasterize_rows_scalar<Mode, true>(t, edges, x0, x1, y0, y1, options, out, counters, on_fragment);
        return;
    }
    if constexpr (Mode == DepthTest::Behind) {  // the second layer is rare enough to take the reference loop
        rasterize_rows_scalar<Mode>(t, edges, x0, x1, y0, y1, options, out, counters, on_fragment);
        return;
    }
    if (!masked && t.exact_in_double && r.x1 - r.x0 >= 8)
        rasterize_rows_simd<Mode>(t, edges, r, x0, x1, y0, y1, options, out, counters, on_fragment);
    else
        rasterize_rows_scalar<Mode>(t, edges, x0, x1, y0, y1, options, out, counters, on_fragment);
}
}  // namespace raster
}  // namespace obscura
