#pragma once
// The pieces of the screen-space AO pass that its files share (ssao.cpp drives the pass;
// point_estimators.cpp, horizon_estimators.cpp, blur.cpp and planar_tiles.cpp hold the rest):
// the pass's inputs, the batch of eight pixels every estimator works on, and the depth taps.
// Internal to ssao/.
//
// A tile's pixels are processed in batches of kLanes = 8 consecutive pixels of a row: every
// per-pixel quantity is a plain float[8] array, and every inner loop runs over the 8 lanes with
// selects instead of branches, so GCC turns each into AVX2 code. The hot loops (hemisphere, gtao,
// the blur, the planar-tile summaries) are written over core/simd.h's f8 with an explicit masked
// vgatherdps for the depth reads: GCC's generic tuning otherwise emits eight scalar loads per
// gather, and its lane-array code spilled. Lanes past the tile's right edge carry a background
// pixel and are not stored. Each method's tile loop lives in the file of its batch function, so
// the compiler may inline one into the other (it does for all but crytek, which is faster as a
// call: see point_estimators.cpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/parallel.h"
#include "core/simd.h"
#include "ssao/ssao.h"

namespace obscura::ssao_detail {
using simd::kLanes;
constexpr float kPi = 3.14159265358979323846f;
// Tangent-plane tolerance, relative to the pixel's depth (about a quarter of a pixel footprint at
// 1080p and 60 degrees): a sample whose surface point lies no more than kPlaneTol * z above the
// pixel's tangent plane never occludes it (hemisphere, ssdo, hbao, gtao). It absorbs the depth
// buffer's rounding, so an open plane reads exactly 0, and it is what makes the planar-tile skip
// exact (see planar_tiles.cpp).
constexpr float kPlaneTol = 1.0f / 4096.0f;

// The lane vocabulary (core/simd.h); clamp01 names both the scalar and the lane form.
using simd::f8;
using simd::i8;
using simd::splat;
using simd::load;
using simd::store;
using simd::load_n;
using simd::store_n;
using simd::select;
using simd::any;
using simd::movemask;
using simd::min;
using simd::max;
using simd::sqrt;
using simd::fma;
using simd::to_int;
using simd::to_float;
using simd::iota;
using simd::gather_masked;
using ::obscura::clamp01;
using simd::clamp01;

// Everything an estimator reads, for one pass: the frame constants, the G-buffer planes and the
// view's constants, flattened.
struct AoPassInputs {
    const AoFrameConstants* k = nullptr;
    int w = 0, h = 0;
    float fw = 0, fh = 0;
    const float* depth = nullptr;
    const float* depth2 = nullptr;  // the second depth layer (AoFrameConstants::layers = 2), else null
    const float* normal[3] = {};
    const float* albedo[3] = {};  // null: albedo 1
    const float* direct[3] = {};  // null: no indirect bounce
    vec3 ambient{0.f};
    float bg = 1e30f;
    vec3 right, up, forward;
    float tan_x = 1, tan_y = 1;
    // 2 / width, 2 / height. View::unproject forms px / width * 2, which rounds differently from
    // px * (2 / width): the AO planes were made with this form (a multiply per lane, no division),
    // and View's form would move them in the last bits.
    float inv_w2 = 0, inv_h2 = 0;
    float proj_x = 0, proj_y = 0;     // width / (2 tan_half_x), height / (2 tan_half_y) (View::project)
    float half_w = 0, half_h = 0;
    float pixel_scale = 0;            // pixels per world unit at depth 1 (View::pixels_per_unit * z)
    float max_screen_radius = 0;      // pixels; caps the march for huge radii

    float unproject_x(float px, float z) const { return (px * inv_w2 - 1.0f) * tan_x * z; }
    float unproject_y(float py, float z) const { return (1.0f - py * inv_h2) * tan_y * z; }
};

// Per-lane state of 8 consecutive pixels (x .. x+7, row y).
struct Batch {
    int x = 0, y = 0, n = 0;
    int valid[kLanes];  // 1 = a covered pixel with a usable normal (int, not bool: keeps the lane loops at one vector width)
    float pz[kLanes], px[kLanes], py[kLanes];  // view-space position
    float nx[kLanes], ny[kLanes], nz[kLanes];  // view-space unit normal
    float vx[kLanes], vy[kLanes], vz[kLanes];  // unit vector to the eye
    int cell[kLanes];                          // 4x4 noise cell
    float tau[kLanes];                         // kPlaneTol * depth
};

// kEye = false: skips the eye vector (a square root and three divisions per lane), which only
// hbao and gtao read.
template <bool kEye = true>
inline __attribute__((always_inline)) void load_batch(const AoPassInputs& pass, int x, int y, int n, Batch& b) {
    b.x = x; b.y = y; b.n = n;
    const int row = y * pass.w;
    for (int l = 0; l < kLanes; ++l) {
        const int in = l < n;
        const int i = row + (in ? x + l : x);
        float z = pass.depth[i];
        float wx = pass.normal[0][i], wy = pass.normal[1][i], wz = pass.normal[2][i];
        float ax = wx * pass.right.x + wy * pass.right.y + wz * pass.right.z;
        float ay = wx * pass.up.x + wy * pass.up.y + wz * pass.up.z;
        float az = wx * pass.forward.x + wy * pass.forward.y + wz * pass.forward.z;
        float len2 = ax * ax + ay * ay + az * az;
        int ok = in & (z < pass.bg) & (z > 0.f) & (len2 > 1e-20f) & (len2 < 1e30f);
        float inv = ok ? 1.0f / std::sqrt(ok ? len2 : 1.f) : 0.f;
        b.valid[l] = ok;
        z = ok ? z : 1.f;
        b.nx[l] = ok ? ax * inv : 0.f;
        b.ny[l] = ok ? ay * inv : 0.f;
        b.nz[l] = ok ? az * inv : -1.f;
        b.pz[l] = z;
        b.px[l] = pass.unproject_x(float(x + l) + 0.5f, z);
        b.py[l] = pass.unproject_y(float(y) + 0.5f, z);
        b.tau[l] = kPlaneTol * z;
        if (!kEye) continue;
        float plen = std::sqrt(b.px[l] * b.px[l] + b.py[l] * b.py[l] + z * z);
        b.vx[l] = -b.px[l] / plen; b.vy[l] = -b.py[l] / plen; b.vz[l] = -z / plen;
    }
    for (int l = 0; l < kLanes; ++l) b.cell[l] = ((y & 3) << 2) | ((x + l) & 3);
}

// Hbao and gtao march their taps along screen lines out to screen_radius; the point methods
// (crytek, hemisphere, ssdo) sample the d-ball in view space, whose projection reaches further.
inline bool is_horizon_method(AoMethod m) { return m == AoMethod::Hbao || m == AoMethod::Gtao; }

// Screen radius in pixels of the world radius d around a point at depth z: measured at the
// near point of the d-ball (depth max(z - d, z/2)), so samples on occluders nearer the camera
// than the pixel are inside the march; capped for huge radii.
inline float screen_radius(const AoPassInputs& pass, float z, float d) {
    float zn = z - d;
    zn = zn > 0.5f * z ? zn : 0.5f * z;
    float r = pass.pixel_scale * d / zn;
    return r < pass.max_screen_radius ? r : pass.max_screen_radius;  // NaN-free: d, z finite
}

// Point-kernel sample at view-space (sx, sy, sz): the pixel it falls in, that pixel's depth and
// surface point. Off-screen or behind the camera: inb = false. Background: far = true.
struct Tap {
    int inb, far;  // int, not bool (see Batch::valid)
    int ix, iy;
    float zs, bx, by, bz;
};
inline Tap tap_point(const AoPassInputs& pass, float sx, float sy, float sz) {
    Tap t;
    int front = sz > 1e-6f;
    float invz = front ? 1.0f / (front ? sz : 1.f) : 0.f;
    float spx = sx * invz * pass.proj_x + pass.half_w;
    float spy = pass.half_h - sy * invz * pass.proj_y;
    t.inb = front & spx >= 0.f & spx < pass.fw & spy >= 0.f & spy < pass.fh;
    t.ix = int(t.inb ? spx : 0.f);
    t.iy = int(t.inb ? spy : 0.f);
    t.ix = t.ix < pass.w ? t.ix : pass.w - 1;
    t.iy = t.iy < pass.h ? t.iy : pass.h - 1;
    t.zs = pass.depth[t.iy * pass.w + t.ix];  // int index: 32-bit gathers
    t.far = !(t.zs < pass.bg) | !(t.zs > 0.f);
    float z = t.far ? 1.f : t.zs;
    t.bx = pass.unproject_x(float(t.ix) + 0.5f, z);
    t.by = pass.unproject_y(float(t.iy) + 0.5f, z);
    t.bz = z;
    return t;
}
// Screen-offset sample (hbao, gtao) over eight lanes: the pixel containing (cx, cy), its depth and
// surface point (tap_point's arithmetic). hit = 0 off-image or on the background. The depth read
// is one vgatherdps masked by the in-image test (masked lanes read the background).
struct Tap8 { i8 hit; f8 bx, by, bz; };
// `plane`: the depth layer read (pass.depth, or pass.depth2 for the second layer).
inline Tap8 tap_pixel8(const AoPassInputs& pass, f8 cx, f8 cy, const float* plane) {
    const i8 inb = (cx >= 0.f) & (cx < pass.fw) & (cy >= 0.f) & (cy < pass.fh);
    // No clamp to w - 1, h - 1 is needed (tap_point has one): in-image lanes have 0 <= cx < w,
    // so truncation gives at most w - 1, and the others are 0.
    const i8 ix = to_int(select(inb, cx, splat(0.f))), iy = to_int(select(inb, cy, splat(0.f)));
    const f8 zs = gather_masked(plane, iy * pass.w + ix, inb, pass.bg);
    Tap8 t;
    t.hit = (zs < pass.bg) & (zs > 0.f);
    const f8 z = select(t.hit, zs, splat(1.f));
    const f8 fx = to_float(ix) + 0.5f, fy = to_float(iy) + 0.5f;
    t.bx = (fx * pass.inv_w2 - 1.0f) * pass.tan_x * z;  // AoPassInputs::unproject_x
    t.by = (1.0f - fy * pass.inv_h2) * pass.tan_y * z;  // AoPassInputs::unproject_y
    t.bz = z;
    return t;
}
inline Tap8 tap_pixel8(const AoPassInputs& pass, f8 cx, f8 cy) { return tap_pixel8(pass, cx, cy, pass.depth); }

// Calls estimate(batch, i0, n) for every batch of the tile, row by row, left to right: i0 is
// the flat index of the batch's first pixel, n <= kLanes its pixels inside the tile.
template <bool kEye, class Estimate>
inline __attribute__((always_inline)) void for_each_batch(const AoPassInputs& pass, const TileRect& r, Estimate&& estimate) {
    for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; x += kLanes) {
            const int n = std::min(kLanes, r.x1 - x);
            Batch b;
            load_batch<kEye>(pass, x, y, n, b);
            estimate(b, y * pass.w + x, n);
        }
}

AoPassInputs make_pass_inputs(const AoFrameConstants& k, const View& view, const GBuffer& gb, const AoInputs& ssdo);

// The estimators over one tile: O into raw (a frame-sized plane) for the tile's pixels; ssdo also
// its colour terms into dir[c], ind[c] (frame-sized).
void crytek_tile(const AoPassInputs& pass, const TileRect& r, float* raw);
void hemisphere_tile(const AoPassInputs& pass, const TileRect& r, float* raw);
void ssdo_tile(const AoPassInputs& pass, const TileRect& r, float* raw, float* const* dir, float* const* ind);
void hbao_tile(const AoPassInputs& pass, const TileRect& r, float* raw);
void gtao_tile(const AoPassInputs& pass, const TileRect& r, float* raw);

// The depth-aware blur of `count` (1 or 7) frame-sized planes src -> dst over one tile (blur.cpp).
void blur_tile(const AoPassInputs& pass, const TileRect& rect, const float* const* src, float* const* dst, int count);

// Planar tiles (planar_tiles.cpp): per-8x8-block summaries of a tile's pixels into `blocks`
// (kBlockFloats per block, bw blocks per row), then the rule over them.
constexpr int kBlock = 8;
constexpr int kBlockFloats = 8;
void summarize_blocks(const AoPassInputs& pass, const TileRect& rect, int bw, float* blocks);
bool planar_tile(const AoPassInputs& pass, const TileRect& r, int bw, int bh, const float* blocks);
}  // namespace obscura::ssao_detail
