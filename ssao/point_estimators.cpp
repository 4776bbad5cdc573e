// The point-sample estimators, crytek, hemisphere and ssdo: points around the pixel in view space,
// each projected to the depth buffer and tested against the surface there.
#include <cmath>

#include "ssao/ssao_internal.h"

namespace obscura::ssao_detail {
namespace {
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
    f8 sz;  // the sample's own view depth (W)
};
// `plane`: the depth layer read (pass.depth, or pass.depth2 for the second layer).
inline DepthTap depth_tap(const AoPassInputs& pass, const SampleImages& s, float kx, float ky, float kz, const float* plane) {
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
    const f8 zs = gather_masked(plane, iy * pass.w + ix, inb, pass.bg);
    DepthTap t;
    t.sz = W;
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
// buffer lies more than depth_bias in front of the point, and the occluder is within d in depth of
// the pixel (ogldev's binary range check). Raw O is the occluded fraction. Known bias: half of
// the ball lies behind any surface, so an open plane reads O_raw ~ 1/2 (exactly 1/2 here, since
// every antipodal pair has one point on each side); the remap O = clamp((O_raw - 1/2) / (1/2), 0, 1)
// maps the open plane to 0 and a fully buried point to 1. Uses no normals (crytek's point).
// noinline: inlined into crytek_tile's loop it took ~12% more CPU time (1080p spheres, 16 samples,
// 1 thread); as a call it runs as fast as in the single-file pass it came from.
__attribute__((noinline)) void crytek_batch(const AoPassInputs& pass, const Batch& b, float* out) {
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
            bool occ = t.inb & !t.far & t.zs < sz - k.depth_bias & b.pz[l] - t.zs < d;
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
// point is occluded when the depth buffer's surface point at its pixel lies more than height_bias
// above it along the pixel's normal: for front-facing surfaces this is LearnOpenGL's depth test
// (the buffer point lies on the sample's eye ray in front of the sample), but measured from the
// pixel centre's reconstructed point, so an open plane reads exactly 0 at any viewing angle
// (a raw depth comparison misclassifies samples within half a pixel of the plane at grazing
// angles). Range check: range_weight of the occluder's distance to the pixel. O = weighted
// occluded fraction: a volume fraction under a centre-weighted density, not the cosine integral.
// kDeep (a second depth layer, or a thickness T): the deep G-buffer's rule (Mara et al. 2016's
// AO, which takes the larger occlusion of the two layers' points per sample): the sample is
// tested against the buffer point of each layer as above, and its weight is the larger of the two.
// With a thickness, a layer's surface at view depth z occupies [z, z + T] (the constant thickness
// of Therrien, Levesque & Gilet 2023's visibility bitmasks): a sample deeper than z + T lies
// behind it, in free space, and that layer does not occlude it.
template <bool kDeep>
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
    float height_min[1024];  // per entry, height_bias + d kz (see below)
    for (int i = 0; i < k.taps; ++i) height_min[i] = k.height_bias + d * k.kernel_z[size_t(i)];
    for (int i = 0; i < k.taps; ++i) {
        const float kx = k.kernel_x[size_t(i)], ky = k.kernel_y[size_t(i)], kz = k.kernel_z[size_t(i)];
        // The buffer point lies more than height_bias above the sample along N: (B - S).N = (B - P).N - d kz
        // (T, B perpendicular to N), and more than tau above the pixel's tangent plane.
        const f8 thr = max(tau, splat(height_min[i]));
        auto weight = [&](const DepthTap& t) {
            const f8 ex = t.bx - px, ey = t.by - py, ez = t.bz - pz;
            const f8 above = fma(ez, nz, fma(ey, ny, ex * nx));
            const f8 dist2 = fma(ez, ez, fma(ey, ey, ex * ex));
            i8 occ = t.hit & (above > thr);
            if constexpr (kDeep)
                if (k.thickness > 0.f) occ = occ & (t.sz <= t.bz + k.thickness);
            // range_weight is 1 within d: the square root only when an occluder lies beyond.
            f8 w = splat(1.f);
            if (any(occ & (dist2 > d2))) w = select(dist2 > d2, range_weight8(sqrt(dist2), inv_d), w);
            return select(occ, w, splat(0.f));
        };
        f8 w = weight(depth_tap(pass, im, kx, ky, kz, pass.depth));
        if constexpr (kDeep)
            if (pass.depth2) w = max(w, weight(depth_tap(pass, im, kx, ky, kz, pass.depth2)));
        acc += w;
    }
    const f8 o = clamp01(acc * (1.0f / float(k.taps)));
    store(out, select(load(b.valid) != 0, o, splat(0.f)));
}

// ---- ssdo (Ritschel, Grosch & Seidel 2009) -------------------------------------------------
// N points P + d lambda_i w_i, w_i cosine-distributed about the normal (Malley), lambda_i in
// [0.1, 1] random, rotated about the normal per cell, tested as in `hemisphere` (height of the
// buffer point above the sample along the normal > height_bias, times range_weight). With cosine-
// distributed directions the mean of V_i = 1 - occluded_i estimates (1/pi) Int V cos, so
//   ssdo_direct = albedo * L_a * (1/N) Sum V_i             (paper eq. 1, constant L_in = L_a),
//   ssdo_indirect = albedo * Sum_i occluded_i * L_s,i * F_i   (paper eq. 2, one bounce),
// where the sender is the buffer point at the sample's pixel, L_s = albedo_s * direct_radiance_s
// (AoInputs::direct_radiance is the sender's direct diffuse light before its albedo), and
// F_i = A_s cos(theta_s) cos(theta_r) / (pi r^2) with the paper's patch area A_s = pi d^2 / N,
// clamped to <= 1/N (a patch cannot send more than its share of the hemisphere; keeps F finite as
// r -> 0). O = 1 - (1/N) Sum V_i goes to ao_raw. No direct_radiance: ssdo_indirect = 0.
// No albedo plane in the G-buffer: albedo 1.
// kDeep: as hemisphere's (a second layer's point occludes too, the larger weight wins; a thickness T
// frees samples deeper than z + T behind a layer's surface). Only the first layer sends the
// bounce: the second has no direct light or albedo plane, so occlusion found only by it is dark.
struct SsdoOut { float o[kLanes], dir[3][kLanes], ind[3][kLanes]; };
template <bool kDeep>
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
            bool hit = t.inb & !t.far & height > k.height_bias & above > b.tau[l];
            if constexpr (kDeep) hit = hit & !(k.thickness > 0.f && sz > t.zs + k.thickness);
            occ[l] = hit ? kw * range_weight(dist, inv_d) : 0.f;
            if constexpr (kDeep) {
                float occ2 = 0.f;
                if (pass.depth2 && t.inb) {
                    const float z2 = pass.depth2[t.iy * pass.w + t.ix];
                    if (z2 < pass.bg && z2 > 0.f && !(k.thickness > 0.f && sz > z2 + k.thickness)) {
                        const float qx = pass.unproject_x(float(t.ix) + 0.5f, z2), qy = pass.unproject_y(float(t.iy) + 0.5f, z2);
                        const float h2 = (qx - sx) * b.nx[l] + (qy - sy) * b.ny[l] + (z2 - sz) * b.nz[l];
                        const float fx = qx - b.px[l], fy = qy - b.py[l], fz = z2 - b.pz[l];
                        const float a2 = fx * b.nx[l] + fy * b.ny[l] + fz * b.nz[l];
                        if (h2 > k.height_bias && a2 > b.tau[l])
                            occ2 = kw * range_weight(std::sqrt(fx * fx + fy * fy + fz * fz), inv_d);
                    }
                }
                occ_sum[l] += occ[l] > occ2 ? occ[l] : occ2;
            } else {
                occ_sum[l] += occ[l];
            }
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
}  // namespace

void crytek_tile(const AoPassInputs& pass, const TileRect& r, float* raw) {
    for_each_batch<false>(pass, r, [&](const Batch& b, int i0, int n) {
        float o[kLanes];
        crytek_batch(pass, b, o);
        for (int l = 0; l < n; ++l) raw[i0 + l] = o[l];
    });
}

void hemisphere_tile(const AoPassInputs& pass, const TileRect& r, float* raw) {
    // One layer, no thickness: the original loop, untouched (kDeep = false), so its bits stay.
    const bool deep = pass.depth2 || pass.k->thickness > 0.f;
    for_each_batch<false>(pass, r, [&](const Batch& b, int i0, int n) {
        float o[kLanes];
        if (deep) hemisphere_batch<true>(pass, b, o);
        else hemisphere_batch<false>(pass, b, o);
        for (int l = 0; l < n; ++l) raw[i0 + l] = o[l];
    });
}

void ssdo_tile(const AoPassInputs& pass, const TileRect& r, float* raw, float* const* dir, float* const* ind) {
    const bool deep = pass.depth2 || pass.k->thickness > 0.f;
    for_each_batch<false>(pass, r, [&](const Batch& b, int i0, int n) {
        SsdoOut s;
        if (deep) ssdo_batch<true>(pass, b, s);
        else ssdo_batch<false>(pass, b, s);
        for (int l = 0; l < n; ++l) raw[i0 + l] = s.o[l];
        for (int c = 0; c < 3; ++c)
            for (int l = 0; l < n; ++l) {
                dir[c][i0 + l] = s.dir[c][l];
                ind[c][i0 + l] = s.ind[c][l];
            }
    });
}
}  // namespace obscura::ssao_detail
