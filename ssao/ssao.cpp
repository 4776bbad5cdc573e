// Screen-space ambient occlusion: five estimators of the occluded fraction O over the G-buffer.
//
// Layout of the work. compute_screen_space_ao builds the per-frame constants once
// (make_ao_frame_constants: sample tables and the 4x4 noise tile), then runs two tile-parallel
// passes: the estimator (ao_raw, and for SSDO its colour planes) and a separable depth-aware blur
// (ao). Inside a tile, pixels are processed in batches of kLanes = 8 consecutive pixels of a row,
// every per-pixel quantity is a plain float[8] array and every inner loop runs over the 8 lanes
// with selects instead of branches, so GCC turns each into AVX2 code. The hot loops (hemisphere,
// gtao, the blur, the planar-tile summaries) are written over f8 (GCC vector extensions) with an
// explicit masked vgatherdps for the depth reads: GCC's generic tuning otherwise emits eight
// scalar loads per gather, and its lane-array code spilled. Lanes past the tile's right edge carry
// a background pixel and are not stored.
//
// Conventions shared by every method:
//  * View space as rasterizer/view.h: x right, y up, z = positive depth. A pixel's position is
//    reconstructed from its depth at the pixel centre with View::unproject's formula (the world
//    position planes are never read: they lose precision far from the origin).
//  * Background (depth >= gb.background_depth, or depth not finite or <= 0): O = 0, and as a
//    sample it is infinitely far, so it never occludes anything.
//  * A sample that projects off-screen (or behind the camera) is unoccluded: the screen has no
//    information there, and darkening every border would be worse than missing occluders.
//  * A pixel whose normal is zero-length or not finite gets O = 0, as does every pixel when the
//    radius is 0, negative or not finite. Outputs are clamped to [0, 1] and never NaN or Inf.
//  * Random numbers come only from core/random.h: the sample tables are keyed on
//    (0, 0, sample index, stream) and the per-pixel noise on (x mod 4, y mod 4, component, stream),
//    so every pass is a pure function of its inputs, bit-identical for any thread count.
//  * The blur (every method): separable, taps -r..r with weight 1/2 at both ends, so on a flat
//    region it averages each of a 2r-periodic pattern's phases exactly once: blur_radius 2 (5x5)
//    removes the 4x4 noise tile exactly. Taps are weighted by the distance of the tap's surface
//    point from the centre pixel's tangent plane and by the agreement of the normals, so the blur
//    does not cross silhouettes or creases. blur_radius 0: ao is a copy of ao_raw.
#include "ssao/ssao.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <vector>

#include "core/error.h"
#include "core/simd.h"
#include "core/parallel.h"
#include "core/random.h"
#include "core/timer.h"
#include "gbuffer/gbuffer.h"

namespace obscura {
namespace {
using simd::kLanes;
constexpr float kPi = 3.14159265358979323846f;
// Tangent-plane tolerance, relative to the pixel's depth (about a quarter of a pixel footprint at
// 1080p and 60 degrees): a sample whose surface point lies no more than kPlaneTol * z above the
// pixel's tangent plane never occludes it (hemisphere, ssdo, hbao, gtao). It absorbs the depth
// buffer's rounding, so an open plane reads exactly 0, and it is what makes the planar-tile skip
// exact (see "Planar tiles" below).
constexpr float kPlaneTol = 1.0f / 4096.0f;

// Streams of random01, one per use, so no two uses share numbers.
enum Stream : uint32_t {
    kStreamKernel = 0x5a0c0001u,
    kStreamKernelLength = 0x5a0c0002u,
    kStreamNoise = 0x5a0c0003u,
    kStreamStep = 0x5a0c0004u,
};

// arccos with |error| <= 2e-8 on [-1, 1] (Abramowitz & Stegun 4.4.46): a polynomial and one
// square root, so it vectorises, unlike std::acos.
inline float acos_poly(float x) {
    float ax = x < 0.f ? -x : x;
    ax = ax > 1.f ? 1.f : ax;
    float p = -0.0012624911f;
    p = p * ax + 0.0066700901f;
    p = p * ax - 0.0170881256f;
    p = p * ax + 0.0308918810f;
    p = p * ax - 0.0501743046f;
    p = p * ax + 0.0889789874f;
    p = p * ax - 0.2145988016f;
    p = p * ax + 1.5707963050f;
    float r = std::sqrt(1.f - ax) * p;
    return x < 0.f ? kPi - r : r;
}
inline float sel(bool c, float a, float b) { return c ? a : b; }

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

// Everything a batch reads: the G-buffer planes and the view's constants, flattened.
struct AoPassInputs {
    const AoFrameConstants* k = nullptr;
    int w = 0, h = 0;
    float fw = 0, fh = 0;
    const float* depth = nullptr;
    const float* normal[3] = {};
    const float* albedo[3] = {};  // null: albedo 1
    const float* direct[3] = {};  // null: no indirect bounce
    vec3 ambient{0.f};
    float bg = 1e30f;
    vec3 right, up, forward;
    float tan_x = 1, tan_y = 1;
    float inv_w2 = 0, inv_h2 = 0;     // 2 / width, 2 / height (View::unproject)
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
    float tau[kLanes];                         // kPlaneTol * depth: see "Planar tiles"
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
// Screen-offset sample (hbao, gtao): the pixel containing (cx, cy), its surface point.
inline Tap tap_pixel(const AoPassInputs& pass, float cx, float cy) {
    Tap t;
    t.inb = cx >= 0.f & cx < pass.fw & cy >= 0.f & cy < pass.fh;
    t.ix = int(t.inb ? cx : 0.f);
    t.iy = int(t.inb ? cy : 0.f);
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

// Range check of the point kernels: an occluder counts fully within d of the pixel and fades
// out smoothly to 0 at 2d (LearnOpenGL's smoothstep(0, 1, d / |dz|) instead attenuates
// occluders well inside d; this is the enjiushi/VulkanLearn PR #14 fix).
inline float range_weight(float dist, float inv_d) {
    float t = 2.f - dist * inv_d;
    t = t < 0.f ? 0.f : (t > 1.f ? 1.f : t);
    return t * t * (3.f - 2.f * t);
}

// Tangent frame per lane: t, b perpendicular to the normal, rotated about it by the cell's
// noise angle (noise_a = cos, noise_b = sin).
inline __attribute__((always_inline)) void rotated_frame(const AoPassInputs& pass, const Batch& b, float* tx, float* ty, float* tz,
                                                         float* bx, float* by, float* bz) {
    // Duff et al. 2017 (core/math.h orthonormal_basis), written out over the lanes.
    const f8 nx = load(b.nx), ny = load(b.ny), nz = load(b.nz);
    const f8 sign = select(nz >= 0.f, splat(1.f), splat(-1.f));
    const f8 a = -1.0f / (sign + nz);
    const f8 c = nx * ny * a;
    const f8 t0x = 1.0f + sign * nx * nx * a, t0y = sign * c, t0z = -sign * nx;
    const f8 b0x = c, b0y = sign + ny * ny * a, b0z = -ny;
    f8 ca, sa;
    for (int l = 0; l < kLanes; ++l) { ca[l] = pass.k->noise_a[b.cell[l]]; sa[l] = pass.k->noise_b[b.cell[l]]; }
    store(tx, ca * t0x + sa * b0x); store(ty, ca * t0y + sa * b0y); store(tz, ca * t0z + sa * b0z);
    store(bx, ca * b0x - sa * t0x); store(by, ca * b0y - sa * t0y); store(bz, ca * b0z - sa * t0z);
}

// ---- point-kernel taps in eight lanes --------------------------------------------------------
// Homogeneous screen images (see hemisphere_batch) of a batch's pixel position P and of its
// tangent frame's axes T, B, N scaled by the radius d.
struct SampleImages {
    f8 x0, y0, w0;        // of P
    f8 xt, yt, wt;        // of d T
    f8 xb, yb, wb;        // of d B
    f8 xn, yn, wn;        // of d N
};
inline SampleImages sample_images(const AoPassInputs& pass, f8 px, f8 py, f8 pz, f8 tx, f8 ty, f8 tz, f8 bx, f8 by, f8 bz, f8 nx,
                                  f8 ny, f8 nz, float d) {
    SampleImages s;
    const float ax = pass.proj_x, aw = pass.half_w, bh = pass.half_h, by_ = pass.proj_y;
    s.x0 = px * ax + pz * aw; s.y0 = pz * bh - py * by_; s.w0 = pz;
    s.xt = (tx * ax + tz * aw) * d; s.yt = (tz * bh - ty * by_) * d; s.wt = tz * d;
    s.xb = (bx * ax + bz * aw) * d; s.yb = (bz * bh - by * by_) * d; s.wb = bz * d;
    s.xn = (nx * ax + nz * aw) * d; s.yn = (nz * bh - ny * by_) * d; s.wn = nz * d;
    return s;
}
// The depth buffer's surface point B at the pixel of the sample P + d (kx T + ky B + kz N).
// hit = 0 when the sample is behind the camera, off-screen, or on the background (B is then a
// finite point at depth 1). The depth read is one masked hardware gather: lanes that miss load
// nothing and read the background depth.
struct DepthTap {
    i8 hit;
    f8 bx, by, bz;
};
inline DepthTap depth_tap(const AoPassInputs& pass, const SampleImages& s, float kx, float ky, float kz) {
    const f8 X = fma(s.xn, splat(kz), fma(s.xb, splat(ky), fma(s.xt, splat(kx), s.x0)));
    const f8 Y = fma(s.yn, splat(kz), fma(s.yb, splat(ky), fma(s.yt, splat(kx), s.y0)));
    const f8 W = fma(s.wn, splat(kz), fma(s.wb, splat(ky), fma(s.wt, splat(kx), s.w0)));
    const i8 front = W > 1e-6f;
    const f8 invw = 1.0f / select(front, W, splat(1.f));
    const f8 spx = X * invw, spy = Y * invw;
    const i8 inb = front & (spx >= 0.f) & (spx < pass.fw) & (spy >= 0.f) & (spy < pass.fh);
    // In-bounds lanes: truncation is floor (spx >= 0) and spx < w gives ix <= w - 1. The others
    // take pixel 0, as tap_point does: their coordinates may be huge (a sample far off screen),
    // and iy * w would overflow (the asan suite's UBSan found it).
    const i8 ix = to_int(select(inb, spx, splat(0.f)));
    const i8 iy = to_int(select(inb, spy, splat(0.f)));
    const f8 zs = gather_masked(pass.depth, iy * pass.w + ix, inb, pass.bg);
    DepthTap t;
    t.hit = (zs < pass.bg) & (zs > 0.f);
    const f8 z = select(t.hit, zs, splat(1.f));
    // AoPassInputs::unproject_x / unproject_y at the pixel centre, same operations.
    const f8 cx = to_float(ix) + 0.5f, cy = to_float(iy) + 0.5f;
    t.bx = (cx * pass.inv_w2 - 1.0f) * pass.tan_x * z;
    t.by = (1.0f - cy * pass.inv_h2) * pass.tan_y * z;
    t.bz = z;
    return t;
}
// range_weight over eight lanes.
inline f8 range_weight8(f8 dist, float inv_d) {
    f8 t = 2.f - dist * inv_d;
    t = min(max(t, splat(0.f)), splat(1.f));
    return t * t * (3.f - 2.f * t);
}

// ---- crytek (Mittring 2007) ---------------------------------------------------------------
// Points in the d-ball around the pixel (uniform in volume, in antipodal pairs), reflected about
// the cell's random unit vector, each depth-tested against the depth buffer: occluded when the
// buffer lies more than `bias` in front of the point, and the occluder is within d in depth of
// the pixel (ogldev's binary range check). Raw O is the occluded fraction. Known bias: half of
// the ball lies behind any surface, so an open plane reads O_raw ~ 1/2 (exactly 1/2 here, since
// every antipodal pair has one point on each side); the remap O = clamp((O_raw - 1/2) / (1/2), 0, 1)
// maps the open plane to 0 and a fully buried point to 1. Uses no normals (crytek's point).
void crytek_batch(const AoPassInputs& pass, const Batch& b, float* out) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius;
    float ra[kLanes], rb[kLanes], rc[kLanes], acc[kLanes];
    for (int l = 0; l < kLanes; ++l) {
        ra[l] = k.noise_a[b.cell[l]]; rb[l] = k.noise_b[b.cell[l]]; rc[l] = k.noise_c[b.cell[l]];
        acc[l] = 0.f;
    }
    const int n = int(k.kernel_x.size());
    for (int i = 0; i < n; ++i) {
        const float kx = k.kernel_x[i], ky = k.kernel_y[i], kz = k.kernel_z[i], kw = k.kernel_weight[i];
        for (int l = 0; l < kLanes; ++l) {
            float dk = 2.f * (kx * ra[l] + ky * rb[l] + kz * rc[l]);
            float sx = b.px[l] + d * (kx - dk * ra[l]);
            float sy = b.py[l] + d * (ky - dk * rb[l]);
            float sz = b.pz[l] + d * (kz - dk * rc[l]);
            Tap t = tap_point(pass, sx, sy, sz);
            bool occ = t.inb & !t.far & t.zs < sz - k.bias & b.pz[l] - t.zs < d;
            acc[l] += occ ? kw : 0.f;
        }
    }
    const float inv_n = 1.0f / float(k.taps);
    for (int l = 0; l < kLanes; ++l) {
        float o = acc[l] * inv_n;
        o = (o - 0.5f) * 2.0f;
        out[l] = b.valid[l] ? clamp01(o) : 0.f;
    }
}

// ---- hemisphere (LearnOpenGL / the course) -------------------------------------------------
// Kernel points in the unit hemisphere around the normal, scaled towards the centre by
// lerp(0.1, 1, (i/N)^2), rotated about the normal by the cell's random angle, scaled by d. A
// point is occluded when the depth buffer's surface point at its pixel lies more than `bias`
// above it along the pixel's normal: for front-facing surfaces this is LearnOpenGL's depth test
// (the buffer point lies on the sample's eye ray in front of the sample), but measured from the
// pixel centre's reconstructed point, so an open plane reads exactly 0 at any viewing angle
// (a raw depth comparison misclassifies samples within half a pixel of the plane at grazing
// angles). Range check: range_weight of the occluder's distance to the pixel. O = weighted
// occluded fraction: a volume fraction under a centre-weighted density, not the cosine integral.
void hemisphere_batch(const AoPassInputs& pass, const Batch& b, float* out) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius, inv_d = 1.0f / d;
    if (!any(load(b.valid) != 0)) {  // background only (silhouettes, the edges of the covered area)
        store(out, splat(0.f));
        return;
    }
    float tx[kLanes], ty[kLanes], tz[kLanes], bx[kLanes], by[kLanes], bz[kLanes];
    rotated_frame(pass, b, tx, ty, tz, bx, by, bz);
    const f8 px = load(b.px), py = load(b.py), pz = load(b.pz);
    const f8 nx = load(b.nx), ny = load(b.ny), nz = load(b.nz);
    // A view-space point s lands at pixel (X / W, Y / W) with X = proj_x s.x + half_w s.z,
    // Y = half_h s.z - proj_y s.y, W = s.z (View::project multiplied through by the depth). X, Y, W
    // are linear in s, so with s = P + d (kx T + ky B + kz N) a sample's (X, Y, W) is the pixel's
    // plus kx, ky, kz times the images of the scaled axes: three FMAs per coordinate, then one
    // division, instead of building s and projecting it.
    const SampleImages im = sample_images(pass, px, py, pz, load(tx), load(ty), load(tz), load(bx), load(by), load(bz), nx, ny, nz, d);
    const f8 tau = load(b.tau);
    const float d2 = d * d;
    f8 acc = splat(0.f);
    // Only the first `taps` kernel entries have weight 1; the rest is padding (weight 0).
    float height_min[1024];  // per entry, bias + d kz (see below)
    for (int i = 0; i < k.taps; ++i) height_min[i] = k.bias + d * k.kernel_z[size_t(i)];
    for (int i = 0; i < k.taps; ++i) {
        const float kx = k.kernel_x[size_t(i)], ky = k.kernel_y[size_t(i)], kz = k.kernel_z[size_t(i)];
        const DepthTap t = depth_tap(pass, im, kx, ky, kz);
        const f8 ex = t.bx - px, ey = t.by - py, ez = t.bz - pz;
        const f8 above = fma(ez, nz, fma(ey, ny, ex * nx));
        const f8 dist2 = fma(ez, ez, fma(ey, ey, ex * ex));
        // The buffer point lies more than `bias` above the sample along N: (B - S).N = (B - P).N - d kz
        // (T, B perpendicular to N), and more than tau above the pixel's tangent plane.
        const f8 thr = max(tau, splat(height_min[i]));
        const i8 occ = t.hit & (above > thr);
        // range_weight is 1 within d: the square root only when an occluder lies beyond.
        f8 w = splat(1.f);
        if (any(occ & (dist2 > d2))) w = select(dist2 > d2, range_weight8(sqrt(dist2), inv_d), w);
        acc += select(occ, w, splat(0.f));
    }
    const f8 o = clamp01(acc * (1.0f / float(k.taps)));
    store(out, select(load(b.valid) != 0, o, splat(0.f)));
}

// Horizon update of a screen-offset sample (gtao, hbao): the cosine between V and the offset X
// from the pixel to the sample's surface point, if that point lies within d of the pixel.
// Rounding the sample to a pixel centre moves it off the slice plane (unit normal a) by up to half
// a pixel, a large angle for the nearest samples; X is slid back into the slice along the pixel's
// tangent plane, X' = X - (X.a) u with u = a - (a.N)/(V.N) V (u.N = 0, u.a = 1, no component along
// the slice's own direction), so a planar surface's samples land exactly on its tangent line in the
// slice. (An orthogonal projection would leave the plane; without either, an open plane at a grazing
// angle reads up to 0.2 occluded.)
// The slice plane's unit normal a and the slide direction u, per lane (structure of arrays).
struct SliceFrames { float ax[kLanes], ay[kLanes], az[kLanes], ux[kLanes], uy[kLanes], uz[kLanes]; };
inline void set_slice_frame(const Batch& b, int l, float ax, float ay, float az, SliceFrames& sf) {
    float an = ax * b.nx[l] + ay * b.ny[l] + az * b.nz[l];
    float vn = b.vx[l] * b.nx[l] + b.vy[l] * b.ny[l] + b.vz[l] * b.nz[l];
    vn = vn >= 0.f ? (vn > 0.05f ? vn : 0.05f) : (vn < -0.05f ? vn : -0.05f);
    float beta = -an / vn;
    sf.ax[l] = ax; sf.ay[l] = ay; sf.az[l] = az;
    sf.ux[l] = ax + beta * b.vx[l]; sf.uy[l] = ay + beta * b.vy[l]; sf.uz[l] = az + beta * b.vz[l];
}
// The running horizon of one side is kept as a ratio, cos h = sign(num) sqrt(|num| / den) with
// num = dot |dot| and den = |X'|^2, so a sample costs no square root or division: t -> t |t| is
// strictly increasing, hence dot / |X'| > c  <=>  dot |dot| den_c > num_c |X'|^2 (den > 0). The
// products are of order distance^4: exact ordering as long as distances stay below ~1e9 units.
// Returns 1 when the sample raised the horizon.
inline int horizon_update(const Batch& b, int l, const Tap& t, float d2, const SliceFrames& sf, float& num, float& den) {
    float ex = t.bx - b.px[l], ey = t.by - b.py[l], ez = t.bz - b.pz[l];
    float r2 = ex * ex + ey * ey + ez * ez;
    float above = ex * b.nx[l] + ey * b.ny[l] + ez * b.nz[l];
    float ea = ex * sf.ax[l] + ey * sf.ay[l] + ez * sf.az[l];
    ex -= ea * sf.ux[l]; ey -= ea * sf.uy[l]; ez -= ea * sf.uz[l];
    float p2 = ex * ex + ey * ey + ez * ez;
    int ok = t.inb & !t.far & (r2 <= d2) & (p2 > 0.f) & (above > b.tau[l]);
    float dot = ex * b.vx[l] + ey * b.vy[l] + ez * b.vz[l];
    float cn = dot * (dot < 0.f ? -dot : dot);
    int up = ok & (cn * den > num * p2);
    num = up ? cn : num;
    den = up ? p2 : den;
    return up;
}
// tap_pixel and horizon_update over eight lanes, same operations (so the same bits); the depth
// read is one vgatherdps masked by the in-image test (masked lanes read the background).
struct Tap8 { i8 hit; f8 bx, by, bz; };
inline Tap8 tap_pixel8(const AoPassInputs& pass, f8 cx, f8 cy) {
    const i8 inb = (cx >= 0.f) & (cx < pass.fw) & (cy >= 0.f) & (cy < pass.fh);
    // tap_pixel's clamps to w - 1, h - 1 never bind: in-image lanes have 0 <= cx < w, so
    // truncation gives at most w - 1, and the others are 0.
    const i8 ix = to_int(select(inb, cx, splat(0.f))), iy = to_int(select(inb, cy, splat(0.f)));
    const f8 zs = gather_masked(pass.depth, iy * pass.w + ix, inb, pass.bg);
    Tap8 t;
    t.hit = (zs < pass.bg) & (zs > 0.f);
    const f8 z = select(t.hit, zs, splat(1.f));
    const f8 fx = to_float(ix) + 0.5f, fy = to_float(iy) + 0.5f;
    t.bx = (fx * pass.inv_w2 - 1.0f) * pass.tan_x * z;  // AoPassInputs::unproject_x
    t.by = (1.0f - fy * pass.inv_h2) * pass.tan_y * z;  // AoPassInputs::unproject_y
    t.bz = z;
    return t;
}
// A batch's pixel and slice frame as vectors (horizon_update's per-lane inputs).
struct Lanes8 {
    f8 px, py, pz, nx, ny, nz, vx, vy, vz, tau, ax, ay, az, ux, uy, uz;
    static Lanes8 of(const Batch& b, const SliceFrames& sf) {
        return {load(b.px), load(b.py), load(b.pz), load(b.nx), load(b.ny), load(b.nz), load(b.vx), load(b.vy),
                load(b.vz), load(b.tau), load(sf.ax), load(sf.ay), load(sf.az), load(sf.ux), load(sf.uy), load(sf.uz)};
    }
};
inline i8 horizon_update8(const Lanes8& L, const Tap8& t, float d2, f8& num, f8& den) {
    f8 ex = t.bx - L.px, ey = t.by - L.py, ez = t.bz - L.pz;
    const f8 r2 = ex * ex + ey * ey + ez * ez;
    const f8 above = ex * L.nx + ey * L.ny + ez * L.nz;
    const f8 ea = ex * L.ax + ey * L.ay + ez * L.az;
    ex -= ea * L.ux; ey -= ea * L.uy; ez -= ea * L.uz;
    const f8 p2 = ex * ex + ey * ey + ez * ez;
    const i8 ok = t.hit & (r2 <= d2) & (p2 > 0.f) & (above > L.tau);
    const f8 dot = ex * L.vx + ey * L.vy + ez * L.vz;
    const f8 cn = dot * select(dot < 0.f, -dot, dot);
    const i8 up = ok & (cn * den > num * p2);
    num = select(up, cn, num);
    den = select(up, p2, den);
    return up;
}
inline float horizon_value(float num, float den) {
    float q = (num < 0.f ? -num : num) / den;
    float c = std::sqrt(q);
    return num < 0.f ? -c : c;
}

// ---- hbao (Bavoil & Sainz 2008) ------------------------------------------------------------
// `directions` screen directions (random rotation per cell), each marched over `steps` pixels
// out to the screen radius (jittered per cell). Angles are elevations in the plane through the
// eye vector V and the direction, measured from the plane normal to V: the tangent elevation t
// comes from the G-buffer normal, plus the angle bias (as a sine). Each sample within d that
// rises above the running horizon adds W(r) (sin h_new - sin h_old), W(r) = 1 - r^2/d^2 (the
// talk's attenuation), and raises the horizon. O = mean over directions. This is the talk's
// solid-angle (uniformly weighted) obscurance, so it does not converge to the cosine integral.
void hbao_batch(const AoPassInputs& pass, const Batch& b, float* out) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius, d2 = d * d, inv_d2 = 1.0f / d2;
    const int nd = k.directions, ns = k.steps;
    float radius_px[kLanes], cxp[kLanes], cyp[kLanes], acc[kLanes];
    for (int l = 0; l < kLanes; ++l) {
        radius_px[l] = screen_radius(pass, b.pz[l], d);
        cxp[l] = float(b.x + l) + 0.5f;
        cyp[l] = float(b.y) + 0.5f;
        acc[l] = 0.f;
    }
    for (int dir = 0; dir < nd; ++dir) {
        float dc[kLanes], ds[kLanes], sin_h[kLanes], ao[kLanes];
        SliceFrames sf;
        for (int l = 0; l < kLanes; ++l) {
            const int e = b.cell[l] * nd + dir;
            dc[l] = k.dir_cos[e]; ds[l] = k.dir_sin[e];
            // Unit direction in the slice plane, perpendicular to V.
            float dv = dc[l] * b.vx[l] + ds[l] * b.vy[l];
            float ox = dc[l] - dv * b.vx[l], oy = ds[l] - dv * b.vy[l], oz = -dv * b.vz[l];
            float ol = std::sqrt(ox * ox + oy * oy + oz * oz);
            ox /= ol; oy /= ol; oz /= ol;
            set_slice_frame(b, l, oy * b.vz[l] - oz * b.vy[l], oz * b.vx[l] - ox * b.vz[l], ox * b.vy[l] - oy * b.vx[l], sf);
            // Tangent T = (V.N) O - (O.N) V lies in the slice and in the tangent plane.
            float vn = b.vx[l] * b.nx[l] + b.vy[l] * b.ny[l] + b.vz[l] * b.nz[l];
            float on = ox * b.nx[l] + oy * b.ny[l] + oz * b.nz[l];
            float tl = std::sqrt(vn * vn + on * on);
            float sin_t = tl > 1e-12f ? -on / (tl > 1e-12f ? tl : 1.f) : 0.f;
            sin_t = vn < 0.f ? -sin_t : sin_t;  // back-facing normal: the tangent's other orientation
            sin_h[l] = sin_t + k.bias;
            ao[l] = 0.f;
        }
        {
            const Lanes8 L = Lanes8::of(b, sf);
            const f8 vdc = load(dc), vds = load(ds), vr = load(radius_px), vcx = load(cxp), vcy = load(cyp);
            f8 vsin = load(sin_h), vao = load(ao);
            for (int s = 0; s < ns; ++s) {
                f8 fr;
                for (int l = 0; l < kLanes; ++l) fr[l] = k.step_fraction[size_t((b.cell[l] * nd + dir) * ns + s)];
                f8 off = 1.0f + fr * (vr - 1.0f);
                off = select(vr > 1.0f, off, splat(1.0f));
                const Tap8 t = tap_pixel8(pass, vcx + vdc * off, vcy - vds * off);
                f8 ex = t.bx - L.px, ey = t.by - L.py, ez = t.bz - L.pz;
                const f8 r2 = ex * ex + ey * ey + ez * ez;
                const f8 above = ex * L.nx + ey * L.ny + ez * L.nz;
                const f8 ea = ex * L.ax + ey * L.ay + ez * L.az;  // back into the slice (see horizon_update)
                ex -= ea * L.ux; ey -= ea * L.uy; ez -= ea * L.uz;
                const f8 p2 = ex * ex + ey * ey + ez * ez;
                const i8 ok = t.hit & (r2 < d2) & (p2 > 0.f) & (above > L.tau);
                const f8 sin_s = (ex * L.vx + ey * L.vy + ez * L.vz) / sqrt(select(ok, p2, splat(1.f)));
                const i8 up = ok & (sin_s > vsin);
                vao += select(up, (1.0f - r2 * inv_d2) * (sin_s - vsin), splat(0.f));
                vsin = select(up, sin_s, vsin);
            }
            store(sin_h, vsin); store(ao, vao);
        }
        for (int l = 0; l < kLanes; ++l) acc[l] += ao[l];
    }
    const float inv_nd = 1.0f / float(nd);
    for (int l = 0; l < kLanes; ++l) out[l] = b.valid[l] ? clamp01(acc[l] * inv_nd) : 0.f;
}

// ---- gtao (Jimenez et al. 2016; XeGTAO's formulation) ------------------------------------------
// `directions` slices through V (random rotation per cell), each searched for its two horizons
// with `steps` samples per side, pixel offsets ((j + jitter)/steps)^step_power * R + 1.3 px (XeGTAO's
// distribution, power 2 there, and minimum offset). A sample counts only if its surface point lies within d of the
// pixel (hard limit: the integral's distance limit; XeGTAO instead fades over 61.5% of the radius),
// so with exact horizons the estimate converges to the limited integral wherever the depth buffer
// represents the geometry. Horizons start at the tangent plane, cos(n -+ pi/2) (XeGTAO's "low
// horizon"), so they never need clamping. Per slice, with n the angle of the normal projected into
// the slice and |pn| its length, the cosine-weighted visible arc is (paper eq. 10)
//   a = |pn| (iarc(h0) + iarc(h1)),  iarc(h) = (cos n + 2 h sin n - cos(2h - n)) / 4,
// and the open-hemisphere value of the same slice is |pn| (cos n + n sin n). Visibility is the sum of
// a over slices divided by the sum of the open values: this ratio is 1 exactly for an open surface at
// any slice count and viewing angle (the mean of |pn|(cos n + n sin n) over uniformly spaced slices is
// 1 only in the limit; XeGTAO instead lerps |pn| towards 1 by 5%), and converges to the same integral.
// No bias, no final power, no 0.03 visibility floor (XeGTAO's artistic terms).
void gtao_batch(const AoPassInputs& pass, const Batch& b, float* out) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius, d2 = d * d;
    const int nd = k.directions, ns = k.steps;
    float radius_px[kLanes], cxp[kLanes], cyp[kLanes], vis[kLanes], open[kLanes];
    int raised[kLanes];  // any horizon above the tangent plane: else O = 0 exactly
    for (int l = 0; l < kLanes; ++l) {
        radius_px[l] = screen_radius(pass, b.pz[l], d);
        cxp[l] = float(b.x + l) + 0.5f;
        cyp[l] = float(b.y) + 0.5f;
        vis[l] = 0.f; open[l] = 0.f;
        raised[l] = 0;
    }
    for (int slice = 0; slice < nd; ++slice) {
        float dc[kLanes], ds[kLanes], cos_n[kLanes], sin_n[kLanes], n_angle[kLanes], pn_len[kLanes];
        float n0[kLanes], q0[kLanes], n1[kLanes], q1[kLanes];  // horizons (see horizon_update), +side, -side
        SliceFrames sf;
        for (int l = 0; l < kLanes; ++l) {
            const int e = b.cell[l] * nd + slice;
            dc[l] = k.dir_cos[e]; ds[l] = k.dir_sin[e];
            // Slice direction (dc, ds, 0) made perpendicular to V; the slice plane's normal is the axis.
            float dv = dc[l] * b.vx[l] + ds[l] * b.vy[l];
            float ox = dc[l] - dv * b.vx[l], oy = ds[l] - dv * b.vy[l], oz = -dv * b.vz[l];
            float ax = oy * b.vz[l] - oz * b.vy[l], ay = oz * b.vx[l] - ox * b.vz[l], az = ox * b.vy[l] - oy * b.vx[l];
            float al = std::sqrt(ax * ax + ay * ay + az * az);
            al = al > 1e-20f ? 1.0f / al : 0.f;
            ax *= al; ay *= al; az *= al;
            set_slice_frame(b, l, ax, ay, az, sf);
            float na = b.nx[l] * ax + b.ny[l] * ay + b.nz[l] * az;
            float pnx = b.nx[l] - ax * na, pny = b.ny[l] - ay * na, pnz = b.nz[l] - az * na;
            float pl = std::sqrt(pnx * pnx + pny * pny + pnz * pnz);
            float sgn = (ox * pnx + oy * pny + oz * pnz) >= 0.f ? 1.f : -1.f;
            float cn = (pnx * b.vx[l] + pny * b.vy[l] + pnz * b.vz[l]) / (pl > 1e-12f ? pl : 1.f);
            cn = pl > 1e-12f ? clamp01(cn) : 1.f;
            pn_len[l] = pl;
            cos_n[l] = cn;
            sin_n[l] = sgn * std::sqrt(1.f - cn * cn);
            n_angle[l] = sgn * acos_poly(cn);
            const float c0 = -sin_n[l], c1 = sin_n[l];  // cos(n + pi/2), cos(n - pi/2)
            n0[l] = c0 * (c0 < 0.f ? -c0 : c0); q0[l] = 1.f;
            n1[l] = c1 * (c1 < 0.f ? -c1 : c1); q1[l] = 1.f;
        }
        {
            const Lanes8 L = Lanes8::of(b, sf);
            const f8 vdc = load(dc), vds = load(ds), vr = load(radius_px), vcx = load(cxp), vcy = load(cyp);
            f8 vn0 = load(n0), vq0 = load(q0), vn1 = load(n1), vq1 = load(q1);
            i8 up = load(raised) != 0;
            for (int s = 0; s < ns; ++s) {
                f8 fr;
                for (int l = 0; l < kLanes; ++l) fr[l] = k.step_fraction[size_t((b.cell[l] * nd + slice) * ns + s)];
                const f8 off = fr * vr + 1.3f;
                const f8 ox = vdc * off, oy = -vds * off;
                up |= horizon_update8(L, tap_pixel8(pass, vcx + ox, vcy + oy), d2, vn0, vq0);
                up |= horizon_update8(L, tap_pixel8(pass, vcx - ox, vcy - oy), d2, vn1, vq1);
            }
            store(n0, vn0); store(q0, vq0); store(n1, vn1); store(q1, vq1);
            for (int l = 0; l < kLanes; ++l) raised[l] = up[l] != 0;
        }
        for (int l = 0; l < kLanes; ++l) {
            const float cn = cos_n[l], sn = sin_n[l];
            const float hc0 = horizon_value(n0[l], q0[l]), hc1 = horizon_value(n1[l], q1[l]);
            // +side: h1 = acos(hc0) in [0, pi]; cos(2 h1 - n) from cos h1, sin h1 (no cos call).
            float c1 = hc0 < -1.f ? -1.f : (hc0 > 1.f ? 1.f : hc0);
            float s1 = std::sqrt(1.f - c1 * c1);
            float h1 = acos_poly(c1);
            float cos21 = (c1 * c1 - s1 * s1) * cn + 2.f * s1 * c1 * sn;
            // -side: h0 = -acos(hc1), sin h0 = -sqrt(1 - hc1^2).
            float c0 = hc1 < -1.f ? -1.f : (hc1 > 1.f ? 1.f : hc1);
            float s0 = -std::sqrt(1.f - c0 * c0);
            float h0 = -acos_poly(c0);
            float cos20 = (c0 * c0 - s0 * s0) * cn + 2.f * s0 * c0 * sn;
            float arc = (cn + 2.f * h0 * sn - cos20) * 0.25f + (cn + 2.f * h1 * sn - cos21) * 0.25f;
            vis[l] += pn_len[l] * arc;
            open[l] += pn_len[l] * (cn + n_angle[l] * sn);
        }
    }
    for (int l = 0; l < kLanes; ++l) {
        float o = open[l] > 1e-6f ? 1.f - vis[l] / (open[l] > 1e-6f ? open[l] : 1.f) : 0.f;
        out[l] = b.valid[l] & raised[l] ? clamp01(o) : 0.f;
    }
}

// ---- ssdo (Ritschel, Grosch & Seidel 2009) -------------------------------------------------
// N points P + d lambda_i w_i, w_i cosine-distributed about the normal (Malley), lambda_i in
// [0.1, 1] random, rotated about the normal per cell, tested as in `hemisphere` (height of the
// buffer point above the sample along the normal > bias, times range_weight). With cosine-
// distributed directions the mean of V_i = 1 - occluded_i estimates (1/pi) Int V cos, so
//   ssdo_direct = albedo * L_a * (1/N) Sum V_i             (paper eq. 1, constant L_in = L_a),
//   ssdo_indirect = albedo * Sum_i occluded_i * L_s,i * F_i   (paper eq. 2, one bounce),
// where the sender is the buffer point at the sample's pixel, L_s = albedo_s * direct_radiance_s
// (SsdoInputs::direct_radiance is the sender's direct diffuse light before its albedo), and
// F_i = A_s cos(theta_s) cos(theta_r) / (pi r^2) with the paper's patch area A_s = pi d^2 / N,
// clamped to <= 1/N (a patch cannot send more than its share of the hemisphere; keeps F finite as
// r -> 0). O = 1 - (1/N) Sum V_i goes to ao_raw. No direct_radiance: ssdo_indirect = 0.
// No albedo plane in the G-buffer: albedo 1.
struct SsdoOut { float o[kLanes], dir[3][kLanes], ind[3][kLanes]; };
void ssdo_batch(const AoPassInputs& pass, const Batch& b, SsdoOut& out) {
    const AoFrameConstants& k = *pass.k;
    const float d = k.radius, inv_d = 1.0f / d;
    const bool indirect = pass.direct[0] && pass.direct[1] && pass.direct[2];
    const bool has_albedo = pass.albedo[0] && pass.albedo[1] && pass.albedo[2];
    float tx[kLanes], ty[kLanes], tz[kLanes], bx[kLanes], by[kLanes], bz[kLanes];
    float occ_sum[kLanes], ind[3][kLanes];
    rotated_frame(pass, b, tx, ty, tz, bx, by, bz);
    for (int l = 0; l < kLanes; ++l) occ_sum[l] = ind[0][l] = ind[1][l] = ind[2][l] = 0.f;
    const int n = int(k.kernel_x.size());
    const float form_scale = d * d / float(k.taps), form_max = 1.0f / float(k.taps);
    for (int i = 0; i < n; ++i) {
        const float kx = d * k.kernel_x[i], ky = d * k.kernel_y[i], kz = d * k.kernel_z[i], kw = k.kernel_weight[i];
        float occ[kLanes];
        int idx[kLanes];
        float ux[kLanes], uy[kLanes], uz[kLanes], r2v[kLanes];
        for (int l = 0; l < kLanes; ++l) {
            float sx = b.px[l] + tx[l] * kx + bx[l] * ky + b.nx[l] * kz;
            float sy = b.py[l] + ty[l] * kx + by[l] * ky + b.ny[l] * kz;
            float sz = b.pz[l] + tz[l] * kx + bz[l] * ky + b.nz[l] * kz;
            Tap t = tap_point(pass, sx, sy, sz);
            float height = (t.bx - sx) * b.nx[l] + (t.by - sy) * b.ny[l] + (t.bz - sz) * b.nz[l];
            float ex = t.bx - b.px[l], ey = t.by - b.py[l], ez = t.bz - b.pz[l];
            float r2 = ex * ex + ey * ey + ez * ez;
            float dist = std::sqrt(r2);
            float above = ex * b.nx[l] + ey * b.ny[l] + ez * b.nz[l];
            bool hit = t.inb & !t.far & height > k.bias & above > b.tau[l];
            occ[l] = hit ? kw * range_weight(dist, inv_d) : 0.f;
            occ_sum[l] += occ[l];
            idx[l] = t.iy * pass.w + t.ix;
            float inv = dist > 0.f ? 1.0f / (dist > 0.f ? dist : 1.f) : 0.f;
            ux[l] = -ex * inv; uy[l] = -ey * inv; uz[l] = -ez * inv;  // unit, sender -> receiver
            r2v[l] = r2;
        }
        if (!indirect) continue;
        for (int l = 0; l < kLanes; ++l) {
            const int j = idx[l];
            // Sender normal to view space.
            float wx = pass.normal[0][j], wy = pass.normal[1][j], wz = pass.normal[2][j];
            float snx = wx * pass.right.x + wy * pass.right.y + wz * pass.right.z;
            float sny = wx * pass.up.x + wy * pass.up.y + wz * pass.up.z;
            float snz = wx * pass.forward.x + wy * pass.forward.y + wz * pass.forward.z;
            float cs = snx * ux[l] + sny * uy[l] + snz * uz[l];
            float cr = -(b.nx[l] * ux[l] + b.ny[l] * uy[l] + b.nz[l] * uz[l]);
            cs = cs > 0.f ? (cs < 1.f ? cs : 1.f) : 0.f;
            cr = cr > 0.f ? (cr < 1.f ? cr : 1.f) : 0.f;
            float ff = form_scale * cs * cr / (r2v[l] > 1e-30f ? r2v[l] : 1e-30f);
            ff = ff < form_max ? ff : form_max;
            ff = ff > 0.f ? ff * occ[l] : 0.f;  // also NaN -> 0
            for (int c = 0; c < 3; ++c) {
                float alb = has_albedo ? pass.albedo[c][j] : 1.f;
                ind[c][l] += ff * alb * pass.direct[c][j];
            }
        }
    }
    const float inv_n = 1.0f / float(k.taps);
    const int row = b.y * pass.w;
    for (int l = 0; l < kLanes; ++l) {
        const int i = row + (l < b.n ? b.x + l : b.x);
        float o = clamp01(occ_sum[l] * inv_n);
        out.o[l] = b.valid[l] ? o : 0.f;
        for (int c = 0; c < 3; ++c) {
            float alb = has_albedo ? pass.albedo[c][i] : 1.f;
            float dv = alb * pass.ambient[c] * (1.f - o);
            float iv = alb * ind[c][l];
            out.dir[c][l] = b.valid[l] & std::isfinite(dv) ? dv : 0.f;
            out.ind[c][l] = b.valid[l] & std::isfinite(iv) ? iv : 0.f;
        }
    }
}

// ---- blur ------------------------------------------------------------------------------------
// The separable depth-aware blur over `count` planes, fused per tile. Tap weight: end taps 1/2,
// others 1; times clamp(1 - plane distance / tau, 0, 1), the tap's surface point's distance from
// the centre's tangent plane, tau = 0.1 d + 2 pixel footprints; times max(0, N_c . N_t)^4 (raw
// G-buffer normals); background and off-image taps 0. The centre tap always has weight 1.
//
// Every pixel's blur inputs are computed once per tile into a thread-local tile-sized scratch
// (BlurTile: the tile grown by r on every side, plus kLanes columns so the lanes of a batch past
// the tile's edge read finite values), so the 2 (2r + 1) taps of a pixel are plain vector loads,
// with no position reconstruction, normal transform or image-edge test per tap. The horizontal
// pass writes the grown tile's rows into the scratch, the vertical pass reads them: the
// intermediate never goes through a full-frame plane, and each half stays in L1/L2.
// Background or off-image pixels get a zero tap normal, which makes their weight exactly 0
// (N_c . 0 = 0), and off-image pixels a finite position and value 0.
struct BlurTile {
    enum Field { kPx, kPy, kPz, kWx, kWy, kWz, kNx, kNy, kNz, kInvTau, kValid, kFields };  // per-pixel blur inputs
    int x0 = 0, y0 = 0, cols = 0, rows = 0;  // scratch pixel (c, rr) is image pixel (x0 + c, y0 + rr)
    float* base = nullptr;
    float* field(int fld) const { return base + size_t(fld) * size_t(rows) * size_t(cols); }
    float* src(int c) const { return field(kFields + c); }            // the planes being blurred
    float* hblur(int c, int count) const { return field(kFields + count + c); }  // after the horizontal pass
};

// Fills one scratch row. The arithmetic is load_batch's (positions from View::unproject at the tap's
// depth, or at depth 1 for the background), so results equal blurring with per-tap reconstruction.
void fill_blur_row(const AoPassInputs& pass, const BlurTile& t, int rr, const float* const* src, int count) {
    const int y = t.y0 + rr;
    const size_t o = size_t(rr) * size_t(t.cols);
    float* px = t.field(BlurTile::kPx) + o; float* py = t.field(BlurTile::kPy) + o; float* pz = t.field(BlurTile::kPz) + o;
    float* wx = t.field(BlurTile::kWx) + o; float* wy = t.field(BlurTile::kWy) + o; float* wz = t.field(BlurTile::kWz) + o;
    float* nx = t.field(BlurTile::kNx) + o; float* ny = t.field(BlurTile::kNy) + o; float* nz = t.field(BlurTile::kNz) + o;
    float* inv_tau = t.field(BlurTile::kInvTau) + o; float* valid = t.field(BlurTile::kValid) + o;
    const bool row_in = y >= 0 && y < pass.h;
    // Image columns [c0, c1) of this row; the rest is off-image.
    const int c0 = row_in ? std::clamp(-t.x0, 0, t.cols) : t.cols, c1 = row_in ? std::clamp(pass.w - t.x0, c0, t.cols) : t.cols;
    const float fy = float(y) + 0.5f;
    auto off_image = [&](int c) {
        px[c] = pass.unproject_x(float(t.x0 + c) + 0.5f, 1.f); py[c] = pass.unproject_y(fy, 1.f); pz[c] = 1.f;
        wx[c] = wy[c] = wz[c] = 0.f;
        nx[c] = ny[c] = 0.f; nz[c] = -1.f;
        inv_tau[c] = 0.f; valid[c] = 0.f;
    };
    for (int c = 0; c < c0; ++c) off_image(c);
    for (int c = c1; c < t.cols; ++c) off_image(c);
    for (int p = 0; p < count; ++p) {
        float* s = t.src(p) + o;
        if (c1 <= c0) { std::fill(s, s + t.cols, 0.f); continue; }
        std::fill(s, s + c0, 0.f);
        std::fill(s + c1, s + t.cols, 0.f);
        if (c1 > c0) std::memcpy(s + c0, src[p] + size_t(y) * size_t(pass.w) + size_t(t.x0 + c0), sizeof(float) * size_t(c1 - c0));
    }
    // Image pixels in chunks of kLanes (the last chunk through a buffer padded with background).
    const float d = pass.k->radius;
    for (int c = c0; c < c1; c += kLanes) {
        const int n = std::min(kLanes, c1 - c);
        const size_t i = size_t(y) * size_t(pass.w) + size_t(t.x0 + c);
        const f8 z = load_n(pass.depth + i, n, pass.bg), rx = load_n(pass.normal[0] + i, n, 0.f), ry = load_n(pass.normal[1] + i, n, 0.f),
                 rz = load_n(pass.normal[2] + i, n, 0.f);
        const i8 fg = (z < pass.bg) & (z > 0.f);
        const f8 ax = rx * pass.right.x + ry * pass.right.y + rz * pass.right.z;
        const f8 ay = rx * pass.up.x + ry * pass.up.y + rz * pass.up.z;
        const f8 az = rx * pass.forward.x + ry * pass.forward.y + rz * pass.forward.z;
        const f8 len2 = ax * ax + ay * ay + az * az;
        const i8 ok = fg & (len2 > 1e-20f) & (len2 < 1e30f);
        const f8 inv = select(ok, 1.0f / sqrt(select(ok, len2, splat(1.f))), splat(0.f));
        const f8 zt = select(fg, z, splat(1.f));
        const f8 fx = to_float(iota(t.x0 + c)) + 0.5f;
        store_n(px + c, n, (fx * pass.inv_w2 - 1.0f) * pass.tan_x * zt);  // AoPassInputs::unproject_x
        store_n(py + c, n, (1.0f - fy * pass.inv_h2) * pass.tan_y * zt);  // AoPassInputs::unproject_y
        store_n(pz + c, n, zt);
        store_n(wx + c, n, select(fg, rx, splat(0.f)));
        store_n(wy + c, n, select(fg, ry, splat(0.f)));
        store_n(wz + c, n, select(fg, rz, splat(0.f)));
        store_n(nx + c, n, select(ok, ax * inv, splat(0.f)));
        store_n(ny + c, n, select(ok, ay * inv, splat(0.f)));
        store_n(nz + c, n, select(ok, az * inv, splat(-1.f)));
        store_n(inv_tau + c, n, 1.0f / (0.1f * d + 2.0f * zt / pass.pixel_scale));
        store_n(valid + c, n, select(ok, splat(1.f), splat(0.f)));
    }
}

// One direction of the blur for the batch of kLanes scratch pixels starting at `centre`; taps at
// centre + o * step, o = -r..r, summed in that order (the centre adds its value with weight 1).
// Writes valid ? sum(w v) / sum(w) : 0 per plane.
// kCount > 0: the plane count as a constant (AO alone: 1), kR >= 0: the radius as a constant (the
// default 2), so the tap and plane loops unroll with everything in registers; -1: runtime values.
template <int kCount, int kR>
inline __attribute__((always_inline)) void blur_lanes(const BlurTile& t, size_t centre, ptrdiff_t step, int r_runtime,
                                                      const float* const* in, float* const* out, size_t out_at,
                                                      int count_runtime) {
    const int r = kR >= 0 ? kR : r_runtime, count = kCount > 0 ? kCount : count_runtime;
    const f8 cpx = load(t.field(BlurTile::kPx) + centre), cpy = load(t.field(BlurTile::kPy) + centre),
             cpz = load(t.field(BlurTile::kPz) + centre);
    const f8 cwx = load(t.field(BlurTile::kWx) + centre), cwy = load(t.field(BlurTile::kWy) + centre),
             cwz = load(t.field(BlurTile::kWz) + centre);
    const f8 cnx = load(t.field(BlurTile::kNx) + centre), cny = load(t.field(BlurTile::kNy) + centre),
             cnz = load(t.field(BlurTile::kNz) + centre);
    const f8 inv_tau = load(t.field(BlurTile::kInvTau) + centre);
    const i8 valid = load(t.field(BlurTile::kValid) + centre) > 0.f;
    const float *tpx = t.field(BlurTile::kPx), *tpy = t.field(BlurTile::kPy), *tpz = t.field(BlurTile::kPz);
    const float *twx = t.field(BlurTile::kWx), *twy = t.field(BlurTile::kWy), *twz = t.field(BlurTile::kWz);
    f8 acc[7], wsum = splat(0.f);
    for (int c = 0; c < count; ++c) acc[c] = splat(0.f);
    for (int o = -r; o <= r; ++o) {
        const size_t j = size_t(ptrdiff_t(centre) + ptrdiff_t(o) * step);
        f8 w = splat(1.f);
        if (o != 0) {
            const float end = o == -r || o == r ? 0.5f : 1.0f;
            const f8 ex = load(tpx + j) - cpx, ey = load(tpy + j) - cpy, ez = load(tpz + j) - cpz;
            f8 plane = ex * cnx + ey * cny + ez * cnz;
            plane = select(plane < 0.f, -plane, plane);
            const f8 wp = 1.f - plane * inv_tau;
            f8 dn = cwx * load(twx + j) + cwy * load(twy + j) + cwz * load(twz + j);
            dn = select(dn > 0.f, dn, splat(0.f));
            dn = dn * dn;
            w = end * wp * dn * dn;
            w = select(w > 0.f, w, splat(0.f));  // NaN -> 0
        }
        wsum += w;
        for (int c = 0; c < count; ++c) acc[c] += w * load(in[c] + j);
    }
    for (int c = 0; c < count; ++c) store(out[c] + out_at, select(valid, acc[c] / wsum, splat(0.f)));
}

template <int kCount, int kR>
void blur_tile_passes(const AoPassInputs& pass, const TileRect& rect, const float* const* src, float* const* dst, int count);

void blur_tile(const AoPassInputs& pass, const TileRect& rect, const float* const* src, float* const* dst, int count) {
    const int r = pass.k->blur_radius;
    if (count == 1 && r == 2) blur_tile_passes<1, 2>(pass, rect, src, dst, count);
    else if (count == 1) blur_tile_passes<1, -1>(pass, rect, src, dst, count);
    else blur_tile_passes<-1, -1>(pass, rect, src, dst, count);
}

template <int kCount, int kR>
void blur_tile_passes(const AoPassInputs& pass, const TileRect& rect, const float* const* src, float* const* dst, int count) {
    const int r = pass.k->blur_radius;
    BlurTile t;
    t.x0 = rect.x0 - r; t.y0 = rect.y0 - r;
    t.cols = (rect.x1 - rect.x0) + 2 * r + kLanes;
    t.rows = (rect.y1 - rect.y0) + 2 * r;
    thread_local std::vector<float> scratch;
    const size_t need = size_t(BlurTile::kFields + 2 * count) * size_t(t.rows) * size_t(t.cols);
    if (scratch.size() < need) scratch.resize(need, 0.f);  // grows to the largest tile once per thread
    t.base = scratch.data();
    for (int rr = 0; rr < t.rows; ++rr) fill_blur_row(pass, t, rr, src, count);
    const float* in[7];
    float* mid[7];
    for (int c = 0; c < count; ++c) { in[c] = t.src(c); mid[c] = t.hblur(c, count); }
    // Horizontal, every scratch row (rows off the image: weight 0 in the vertical pass, value 0).
    for (int rr = 0; rr < t.rows; ++rr)
        for (int x = rect.x0; x < rect.x1; x += kLanes) {
            const size_t centre = size_t(rr) * size_t(t.cols) + size_t(x - t.x0);
            blur_lanes<kCount, kR>(t, centre, 1, r, in, mid, centre, count);
        }
    // Vertical, the tile's rows, into a batch buffer, then the tile's columns of dst.
    const float* midc[7];
    for (int c = 0; c < count; ++c) midc[c] = mid[c];
    float row_out[7][kLanes];
    float* outp[7];
    for (int c = 0; c < count; ++c) outp[c] = row_out[c];
    for (int y = rect.y0; y < rect.y1; ++y)
        for (int x = rect.x0; x < rect.x1; x += kLanes) {
            const size_t centre = size_t(y - t.y0) * size_t(t.cols) + size_t(x - t.x0);
            blur_lanes<kCount, kR>(t, centre, t.cols, r, midc, outp, 0, count);
            const int n = std::min(kLanes, rect.x1 - x);
            for (int c = 0; c < count; ++c) store_n(dst[c] + size_t(y) * size_t(pass.w) + size_t(x), n, load(row_out[c]));
        }
}

// ---- planar tiles ------------------------------------------------------------------------------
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
constexpr int kBlock = 8;
constexpr int kBlockFloats = 8;  // state, n (view, 3), e_min, e_max, max |B|_1, z_min
constexpr float kBlockEmpty = 0.f, kBlockPlanar = 1.f, kBlockMixed = 2.f;
constexpr float kNormalTol = 2e-6f;
constexpr float kMaxSkipRadius = 256.f;

// Eight lanes per block row; n0 is the normal of the first covered pixel in scan order, and the
// minima and maxima are exact, so the summary does not depend on the lane order.
void summarize_blocks(const AoPassInputs& pass, const TileRect& rect, int bw, float* blocks) {
    static_assert(kBlock == kLanes, "one block row is one batch of lanes");
    for (int by0 = rect.y0; by0 < rect.y1; by0 += kBlock)
        for (int bx0 = rect.x0; bx0 < rect.x1; bx0 += kBlock) {
            float* B = blocks + (size_t(by0 / kBlock) * size_t(bw) + size_t(bx0 / kBlock)) * kBlockFloats;
            const int rows = std::min(by0 + kBlock, rect.y1) - by0, n = std::min(kBlock, rect.x1 - bx0);
            const f8 fx = to_float(iota(bx0)) + 0.5f;
            float state = kBlockEmpty, n0x = 0, n0y = 0, n0z = 0;
            f8 lo = splat(1e38f), hi = splat(-1e38f), bs = splat(0.f), zm = splat(1e38f);
            // Row by row, stopping at the first row that makes the block mixed (most blocks of a
            // curved surface: their summary is then never read).
            for (int r = 0; r < rows && state != kBlockMixed; ++r) {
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
                if (any(cov & ~ok)) { state = kBlockMixed; break; }
                const f8 inv = 1.0f / sqrt(select(ok, len2, splat(1.f)));
                const f8 vx = ax * inv, vy = ay * inv, vz = az * inv;
                if (state == kBlockEmpty) {  // n0: the first covered pixel in scan order
                    const int l0 = __builtin_ctz(unsigned(m));
                    state = kBlockPlanar; n0x = vx[l0]; n0y = vy[l0]; n0z = vz[l0];
                }
                const f8 dx = vx - n0x, dy = vy - n0y, dz = vz - n0z;
                const i8 near = (max(dx, -dx) <= kNormalTol) & (max(dy, -dy) <= kNormalTol) & (max(dz, -dz) <= kNormalTol);
                if (any(cov & ~near)) { state = kBlockMixed; break; }
                const f8 px = (fx * pass.inv_w2 - 1.0f) * pass.tan_x * z;                       // AoPassInputs::unproject_x
                const f8 py = (1.0f - (float(by0 + r) + 0.5f) * pass.inv_h2) * pass.tan_y * z;  // AoPassInputs::unproject_y
                const f8 e = n0x * px + n0y * py + n0z * z;
                const f8 b1 = max(px, -px) + max(py, -py) + z;
                lo = min(lo, select(cov, e, splat(1e38f))); hi = max(hi, select(cov, e, splat(-1e38f)));
                bs = max(bs, select(cov, b1, splat(0.f))); zm = min(zm, select(cov, z, splat(1e38f)));
            }
            float emin = 1e38f, emax = -1e38f, bsum = 0, zmin = 1e38f;
            for (int l = 0; l < kLanes; ++l) {
                emin = std::min(emin, lo[l]); emax = std::max(emax, hi[l]); bsum = std::max(bsum, bs[l]); zmin = std::min(zmin, zm[l]);
            }
            B[0] = state; B[1] = n0x; B[2] = n0y; B[3] = n0z; B[4] = emin; B[5] = emax; B[6] = bsum; B[7] = zmin;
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
    if (k.method == AoMethod::Gtao || k.method == AoMethod::Hbao) {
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

AoPassInputs make_pass_inputs(const AoFrameConstants& k, const View& view, const GBuffer& gb, const SsdoInputs& ssdo) {
    AoPassInputs pass;
    pass.k = &k;
    pass.w = gb.width; pass.h = gb.height;
    pass.fw = float(pass.w); pass.fh = float(pass.h);
    pass.depth = gb.depth.data.data();
    for (int c = 0; c < 3; ++c) {
        pass.normal[c] = gb.normal[c].data.data();
        pass.albedo[c] = gb.albedo[c].data.size() == gb.depth.data.size() ? gb.albedo[c].data.data() : nullptr;
        const Plane<float>* p = ssdo.direct_radiance[c];
        pass.direct[c] = p && p->data.size() == gb.depth.data.size() ? p->data.data() : nullptr;
    }
    pass.ambient = ssdo.ambient;
    pass.bg = gb.background_depth;
    pass.right = view.right; pass.up = view.up; pass.forward = view.forward;
    pass.tan_x = view.tan_half_x; pass.tan_y = view.tan_half_y;
    pass.inv_w2 = 2.0f / float(pass.w); pass.inv_h2 = 2.0f / float(pass.h);
    pass.proj_x = float(pass.w) / (2.0f * view.tan_half_x);
    pass.proj_y = float(pass.h) / (2.0f * view.tan_half_y);
    pass.half_w = 0.5f * float(pass.w); pass.half_h = 0.5f * float(pass.h);
    pass.pixel_scale = view.pixels_per_unit(1.0f);
    pass.max_screen_radius = float(pass.w + pass.h);
    return pass;
}

void ensure(Plane<float>& p, int w, int h) {
    if (p.width != w || p.height != h || p.data.size() != size_t(w) * size_t(h)) p = Plane<float>(w, h);
}
}  // namespace

AoMethod parse_ao_method(const std::string& name) {
    static const std::pair<const char*, AoMethod> table[] = {
        {"none", AoMethod::None},       {"crytek", AoMethod::Crytek}, {"hemisphere", AoMethod::Hemisphere},
        {"hbao", AoMethod::Hbao},       {"gtao", AoMethod::Gtao},     {"ssdo", AoMethod::Ssdo},
        {"raytraced", AoMethod::Raytraced}};
    for (const auto& [n, m] : table)
        if (name == n) return m;
    throw Error("unknown AO method '" + name + "' (valid: none, crytek, hemisphere, hbao, gtao, ssdo, raytraced)");
}

const char* ao_method_name(AoMethod m) {
    switch (m) {
        case AoMethod::None: return "none";
        case AoMethod::Crytek: return "crytek";
        case AoMethod::Hemisphere: return "hemisphere";
        case AoMethod::Hbao: return "hbao";
        case AoMethod::Gtao: return "gtao";
        case AoMethod::Ssdo: return "ssdo";
        case AoMethod::Raytraced: return "raytraced";
    }
    return "unknown";
}

// Samples -> tables. Point kernels (crytek, hemisphere, ssdo): N points, N depth reads.
// hbao: directions = floor(sqrt N), steps = floor(N / directions) (16 -> 4 x 4, 32 -> 5 x 6).
// gtao: slices = floor(sqrt(N / 2)), steps per side = round(N / (2 slices)), so N = slices x 2 x
// steps depth reads (16 -> 2 x 2 x 4; 18 -> 3 x 2 x 3 = XeGTAO High; 1 -> 1 x 2 x 1 = 2 reads).
// `taps` is the count actually made.
AoFrameConstants make_ao_frame_constants(const AoSettings& settings, const View& view) {
    AoFrameConstants k;
    k.method = settings.method;
    const int n = std::clamp(settings.samples, 1, 1024);
    const bool radius_ok = std::isfinite(settings.radius) && settings.radius > 0.f;
    k.radius = radius_ok ? settings.radius : 0.f;
    float bias = std::isfinite(settings.bias) ? std::clamp(settings.bias, 0.0f, 0.25f) : 0.0f;
    k.bias = settings.method == AoMethod::Hbao ? bias : bias * k.radius;
    k.blur_radius = std::clamp(settings.blur_radius, 0, 16);

    auto pad_kernel = [&](int count) {
        const int padded = (count + kLanes - 1) / kLanes * kLanes;
        k.kernel_x.assign(size_t(padded), 0.f); k.kernel_y.assign(size_t(padded), 0.f);
        k.kernel_z.assign(size_t(padded), 0.f); k.kernel_weight.assign(size_t(padded), 0.f);
        std::fill(k.kernel_weight.begin(), k.kernel_weight.begin() + count, 1.f);
    };
    for (int c = 0; c < 16; ++c) {
        float u = random01(uint32_t(c & 3), uint32_t(c >> 2), 0, kStreamNoise);
        float v = random01(uint32_t(c & 3), uint32_t(c >> 2), 1, kStreamNoise);
        if (settings.method == AoMethod::Crytek) {  // uniform unit vector to reflect about
            float z = 1.f - 2.f * u, s = std::sqrt(std::max(0.f, 1.f - z * z)), phi = 2.f * kPi * v;
            k.noise_a[c] = s * std::cos(phi); k.noise_b[c] = s * std::sin(phi); k.noise_c[c] = z;
        } else {  // rotation about the normal
            k.noise_a[c] = std::cos(2.f * kPi * u); k.noise_b[c] = std::sin(2.f * kPi * u);
        }
    }
    switch (settings.method) {
        case AoMethod::Crytek: {
            // Antipodal pairs of points uniform in the unit ball (radius cbrt(u)).
            pad_kernel(n);
            for (int i = 0; i < n; i += 2) {
                float u = random01(uint32_t(i), 0, 0, kStreamKernel), v = random01(uint32_t(i), 0, 1, kStreamKernel);
                float z = 1.f - 2.f * u, s = std::sqrt(std::max(0.f, 1.f - z * z)), phi = 2.f * kPi * v;
                float r = std::cbrt(random01(uint32_t(i), 0, 0, kStreamKernelLength));
                vec3 p(r * s * std::cos(phi), r * s * std::sin(phi), r * z);
                k.kernel_x[size_t(i)] = p.x; k.kernel_y[size_t(i)] = p.y; k.kernel_z[size_t(i)] = p.z;
                if (i + 1 < n) { k.kernel_x[size_t(i) + 1] = -p.x; k.kernel_y[size_t(i) + 1] = -p.y; k.kernel_z[size_t(i) + 1] = -p.z; }
            }
            k.taps = n;
            break;
        }
        case AoMethod::Hemisphere: {
            // LearnOpenGL ssao.cpp: (2u-1, 2v-1, w) normalised, times a random length, times
            // lerp(0.1, 1, (i/N)^2).
            pad_kernel(n);
            for (int i = 0; i < n; ++i) {
                vec3 p(2.f * random01(uint32_t(i), 0, 0, kStreamKernel) - 1.f, 2.f * random01(uint32_t(i), 0, 1, kStreamKernel) - 1.f,
                       random01(uint32_t(i), 0, 2, kStreamKernel));
                p = safe_normalize(p, vec3(0, 0, 1));
                float t = float(i) / float(n);
                float scale = 0.1f + 0.9f * t * t;
                p *= random01(uint32_t(i), 0, 0, kStreamKernelLength) * scale;
                k.kernel_x[size_t(i)] = p.x; k.kernel_y[size_t(i)] = p.y; k.kernel_z[size_t(i)] = p.z;
            }
            k.taps = n;
            break;
        }
        case AoMethod::Ssdo: {
            // Cosine-distributed directions (Malley: uniform disk lifted to the hemisphere, with
            // stratified radius), lengths lambda in [0.1, 1].
            pad_kernel(n);
            for (int i = 0; i < n; ++i) {
                float u = (float(i) + random01(uint32_t(i), 0, 0, kStreamKernel)) / float(n);
                float phi = 2.f * kPi * random01(uint32_t(i), 0, 1, kStreamKernel);
                float rr = std::sqrt(u);
                vec3 w(rr * std::cos(phi), rr * std::sin(phi), std::sqrt(std::max(0.f, 1.f - u)));
                float lambda = 0.1f + 0.9f * random01(uint32_t(i), 0, 0, kStreamKernelLength);
                k.kernel_x[size_t(i)] = lambda * w.x; k.kernel_y[size_t(i)] = lambda * w.y; k.kernel_z[size_t(i)] = lambda * w.z;
            }
            k.taps = n;
            break;
        }
        case AoMethod::Hbao:
        case AoMethod::Gtao: {
            const bool gtao = settings.method == AoMethod::Gtao;
            int dirs, steps;
            if (gtao) {
                dirs = std::max(1, int(std::floor(std::sqrt(float(n) / 2.f))));
                steps = std::max(1, int(std::lround(float(n) / float(2 * dirs))));
                k.taps = dirs * 2 * steps;
            } else {
                dirs = std::max(1, int(std::floor(std::sqrt(float(n)))));
                steps = std::max(1, n / dirs);
                k.taps = dirs * steps;
            }
            k.directions = dirs; k.steps = steps;
            k.dir_cos.resize(size_t(16 * dirs)); k.dir_sin.resize(size_t(16 * dirs));
            k.step_fraction.resize(size_t(16 * dirs * steps));
            const float span = gtao ? kPi : 2.f * kPi;  // a gtao slice covers both sides
            const float power = std::isfinite(settings.step_power) ? std::clamp(settings.step_power, 1.f, 3.f) : 1.f;
            for (int c = 0; c < 16; ++c) {
                const float rot = random01(uint32_t(c & 3), uint32_t(c >> 2), 2, kStreamNoise);
                const float jitter = random01(uint32_t(c & 3), uint32_t(c >> 2), 3, kStreamNoise);
                for (int s = 0; s < dirs; ++s) {
                    float phi = (float(s) + rot) / float(dirs) * span;
                    k.dir_cos[size_t(c * dirs + s)] = std::cos(phi);
                    k.dir_sin[size_t(c * dirs + s)] = std::sin(phi);
                    for (int j = 0; j < steps; ++j) {
                        float fr;
                        if (gtao) {  // XeGTAO: per-step noise frac(jitter + (slice + step * slices) * golden)
                            float g = jitter + float(s + j * dirs) * 0.6180339887f;
                            g -= std::floor(g);
                            fr = (float(j) + g) / float(steps);
                        } else {
                            fr = (float(j) + jitter) / float(steps);
                        }
                        fr = power == 1.f ? fr : std::pow(fr, power);
                        k.step_fraction[size_t((c * dirs + s) * steps + j)] = fr;
                    }
                }
            }
            break;
        }
        case AoMethod::None:
        case AoMethod::Raytraced:
            break;
    }
    return k;
}

void compute_screen_space_ao(const AoSettings& settings, const View& view, const GBuffer& gb, const SsdoInputs& ssdo,
                             AoOutput& out, AoStats& stats) {
    Stopwatch clock;
    if (settings.method == AoMethod::None || settings.method == AoMethod::Raytraced)
        throw Error(std::string("compute_screen_space_ao: '") + ao_method_name(settings.method) + "' is not a screen-space AO method");
    const int w = gb.width, h = gb.height;
    const size_t count = size_t(std::max(w, 0)) * size_t(std::max(h, 0));
    if (w <= 0 || h <= 0 || gb.depth.data.size() != count || gb.normal[0].data.size() != count ||
        gb.normal[1].data.size() != count || gb.normal[2].data.size() != count)
        throw Error("compute_screen_space_ao: the G-buffer needs depth and normal planes of " + std::to_string(w) + "x" +
                    std::to_string(h));
    const AoFrameConstants k = make_ao_frame_constants(settings, view);
    const bool is_ssdo = settings.method == AoMethod::Ssdo;
    const bool blur = k.blur_radius > 0 && k.radius > 0.f;
    ensure(out.ao, w, h);
    ensure(out.ao_raw, w, h);
    for (int c = 0; c < 3; ++c) {
        if (is_ssdo) { ensure(out.ssdo_direct[c], w, h); ensure(out.ssdo_indirect[c], w, h); }
        else { out.ssdo_direct[c] = Plane<float>(); out.ssdo_indirect[c] = Plane<float>(); }
    }
    for (int c = 0; c < 6; ++c) {
        if (is_ssdo && blur) ensure(out.scratch_ssdo[c], w, h);
        else out.scratch_ssdo[c] = Plane<float>();
    }
    // SSDO's colour terms: straight into the outputs without a blur, else into scratch planes that
    // the blur reads (it cannot run in place: a tile's blur reads its neighbours' pixels).
    float* col_dir[3] = {};
    float* col_ind[3] = {};
    if (is_ssdo)
        for (int c = 0; c < 3; ++c) {
            col_dir[c] = (blur ? out.scratch_ssdo[2 * c] : out.ssdo_direct[c]).data.data();
            col_ind[c] = (blur ? out.scratch_ssdo[2 * c + 1] : out.ssdo_indirect[c]).data.data();
        }
    const AoPassInputs pass = make_pass_inputs(k, view, gb, ssdo);
    const TileGrid grid(w, h);
    out.scratch_tiles.assign(size_t(grid.count()), 0);
    out.scratch_pixels.assign(size_t(grid.count()), 0);
    uint8_t* const tile_state = out.scratch_tiles.data();  // 0 no covered pixel, 1 estimated, 2 planar (skipped)
    uint64_t* const tile_pixels = out.scratch_pixels.data();

    // Block summaries for the planar-tile rule.
    const bool planar_rule = settings.skip_planar_tiles && settings.method != AoMethod::Crytek && k.radius > 0.f;
    const int bw = (w + kBlock - 1) / kBlock, bh = (h + kBlock - 1) / kBlock;
    if (planar_rule) {
        out.scratch_blocks.resize(size_t(bw) * size_t(bh) * kBlockFloats);
        float* blocks = out.scratch_blocks.data();
        parallel_for_tiles(grid, [&](const TileRect& r, int) { summarize_blocks(pass, r, bw, blocks); });
    }

    // Pass 1: the estimator.
    parallel_for_tiles(grid, [&](const TileRect& r, int tile) {
        uint64_t pixels = 0;
        for (int y = r.y0; y < r.y1; ++y) {
            const float* z = gb.depth.row(y);
            for (int x = r.x0; x < r.x1; ++x) pixels += z[x] < gb.background_depth && z[x] > 0.f ? 1 : 0;
        }
        tile_pixels[tile] = pixels;
        const bool planar = pixels > 0 && planar_rule && planar_tile(pass, r, bw, bh, out.scratch_blocks.data());
        tile_state[tile] = pixels == 0 ? 0 : planar ? 2 : 1;
        const bool run = pixels > 0 && k.radius > 0.f && !planar;
        for (int y = r.y0; y < r.y1; ++y) {
            float* raw = out.ao_raw.row(y);
            for (int x = r.x0; x < r.x1; x += kLanes) {
                const int n = std::min(kLanes, r.x1 - x);
                const int i0 = y * w + x;
                if (!run) {
                    std::fill(raw + x, raw + x + n, 0.f);
                    if (is_ssdo)
                        for (int c = 0; c < 3; ++c) {
                            // Planar: O = 0, so the direct term is albedo L_a (as ssdo_batch computes it).
                            for (int l = 0; l < n; ++l) {
                                float dv = 0.f;
                                if (planar && gb.covered(size_t(i0 + l))) {
                                    float alb = pass.albedo[c] ? pass.albedo[c][i0 + l] : 1.f;
                                    dv = alb * pass.ambient[c] * (1.f - 0.f);
                                    dv = std::isfinite(dv) ? dv : 0.f;
                                }
                                col_dir[c][i0 + l] = dv;
                                col_ind[c][i0 + l] = 0.f;
                            }
                        }
                    continue;
                }
                Batch b;
                if (settings.method == AoMethod::Hbao || settings.method == AoMethod::Gtao) load_batch<true>(pass, x, y, n, b);
                else load_batch<false>(pass, x, y, n, b);
                float o[kLanes];
                switch (settings.method) {
                    case AoMethod::Crytek: crytek_batch(pass, b, o); break;
                    case AoMethod::Hemisphere: hemisphere_batch(pass, b, o); break;
                    case AoMethod::Hbao: hbao_batch(pass, b, o); break;
                    case AoMethod::Gtao: gtao_batch(pass, b, o); break;
                    case AoMethod::Ssdo: {
                        SsdoOut s;
                        ssdo_batch(pass, b, s);
                        for (int l = 0; l < kLanes; ++l) o[l] = s.o[l];
                        for (int c = 0; c < 3; ++c)
                            for (int l = 0; l < n; ++l) {
                                col_dir[c][i0 + l] = s.dir[c][l];
                                col_ind[c][i0 + l] = s.ind[c][l];
                            }
                        break;
                    }
                    default: std::fill(o, o + kLanes, 0.f); break;
                }
                for (int l = 0; l < n; ++l) raw[x + l] = o[l];
            }
        }
    });

    // Pass 2: the blur, ao_raw (and the SSDO planes) -> ao, fused per tile.
    if (!blur) {
        out.ao.data = out.ao_raw.data;
    } else {
        const int planes = is_ssdo ? 7 : 1;
        const float* src[7];
        float* dst[7];
        src[0] = out.ao_raw.data.data();
        dst[0] = out.ao.data.data();
        for (int c = 0; c < 3 && is_ssdo; ++c) {
            src[1 + c] = col_dir[c]; dst[1 + c] = out.ssdo_direct[c].data.data();
            src[4 + c] = col_ind[c]; dst[4 + c] = out.ssdo_indirect[c].data.data();
        }
        parallel_for_tiles(grid, [&](const TileRect& rect, int tile) {
            // Empty tiles: every output 0. Planar tiles: every raw value the blur would read is 0
            // (the rule covers the blur halo), so O is 0; SSDO's colour terms still need the blur.
            const int zero_planes = tile_state[tile] == 0 ? planes : (tile_state[tile] == 2 && !is_ssdo) ? 1 : 0;
            if (zero_planes > 0) {
                for (int y = rect.y0; y < rect.y1; ++y)
                    for (int c = 0; c < zero_planes; ++c) std::fill(dst[c] + y * w + rect.x0, dst[c] + y * w + rect.x1, 0.f);
                return;
            }
            blur_tile(pass, rect, src, dst, planes);
        });
    }

    stats.tiles_skipped = 0;
    stats.tiles_planar = 0;
    stats.pixels = 0;
    for (int t = 0; t < grid.count(); ++t) {
        stats.tiles_skipped += tile_state[t] != 1 ? 1 : 0;
        stats.tiles_planar += tile_state[t] == 2 ? 1 : 0;
        stats.pixels += tile_pixels[t];
    }
    stats.samples_per_pixel = k.taps;
    stats.ms = clock.ms();
}
}  // namespace obscura
