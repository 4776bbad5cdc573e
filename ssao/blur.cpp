// The depth-aware blur, ao_raw (and SSDO's colour planes) -> ao.
#include <algorithm>
#include <cstddef>
#include <cstring>
#include <vector>

#include "ssao/ssao_internal.h"

namespace obscura::ssao_detail {
namespace {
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
}  // namespace

void blur_tile(const AoPassInputs& pass, const TileRect& rect, const float* const* src, float* const* dst, int count) {
    const int r = pass.k->blur_radius;
    if (count == 1 && r == 2) blur_tile_passes<1, 2>(pass, rect, src, dst, count);
    else if (count == 1) blur_tile_passes<1, -1>(pass, rect, src, dst, count);
    else blur_tile_passes<-1, -1>(pass, rect, src, dst, count);
}
}  // namespace obscura::ssao_detail
