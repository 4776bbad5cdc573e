// Cone-traced AO (voxel.h; Crassin et al. 2011, section 4, with AO as the cones' accumulated
// opacity). The estimate of O(p, n) = 1/pi Integral V_d (n . w) dw:
//  * Directions: Malley's method. Cosine-weighted directions are uniform in area on the unit disk
//    under the hemisphere, so K points of a stratified disk set (Vogel's golden-angle spiral,
//    r_i = sqrt((i + 1/2) / K), phi_i = i * golden angle) lifted to the hemisphere carry equal
//    weight 1/K: O ~ 1/K sum_i a_i, a_i the opacity cone i gathers within d.
//  * Each cone marches from its apex p + offset n (offset = start_offset voxels) through segments
//    one voxel of the mip level its diameter 2 u tan(half_angle) at the segment's start u picks
//    (the finest level whose voxel is no larger: Crassin's step by the diameter, rounded to the
//    level), the last one cut at the radius, sampled at their midpoints. The march (t, level,
//    length) depends only on the settings: one table for every pixel (build_march).
//  * Level 0 is read nearest (occupancy), levels m >= 1 trilinear over the 8 voxels around the
//    sample, each voxel as area, not volume: min(1, coverage x 2^m) = min(count, 4^m) / 4^m, the
//    fraction of its cross-section a one-voxel-thick layer of surface voxels shadows (a thin wall
//    read as volume at a coarse level, 2^-m of that, is the leak that biased AO low). Front to
//    back in transmittance, T <- T (1 - alpha)^(step / voxel read), the exponent 2^(cone level -
//    read level) by squaring (the cut last segment: its fraction, by pow).
//  * A sample's lookup voxels must not hold the surface's own voxels: those lie within L1(n) s of
//    the tangent plane (a conservative voxel touches it); level 0's voxel reaches L1(n) s from the
//    sample and a level-m footprint L1(n) 1.5 2^m s, so a sample h above the tangent plane reads
//    level 0 only when h > 2 L1(n) s and level m only when h > L1(n) (1.5 2^m + 1) s, a coarser
//    level giving way to a finer one, and none to no sample. The part of a cone below the tangent
//    plane is outside the hemisphere, so this drops no term of the integral; it is what makes an
//    open floor exactly 0.
//  * Skips that change no bit: a cone ends where its axis leaves the grid (a box: the axis is in
//    it over one interval), and a box of space found empty (the coarsest empty ancestor of an
//    empty lookup, or an all-empty footprint) answers 0 for samples inside it, for every cone of
//    the pixel.
#include <cmath>
#include <vector>

#include "core/error.h"
#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr float kGoldenAngle = 2.39996322972865332f;  // pi (3 - sqrt 5)

// A settings' cones in the tangent frame (z = normal), and the march every pixel shares: the
// samples' distances t and the mip level each one's diameter picks depend only on the settings,
// not on the pixel, so they are computed once (a pixel's only per-sample choice is the level the
// height above its tangent plane allows).
struct ConeTable {
    std::vector<vec3> directions;
    float tan_half = 0.0f, radius = 0.0f, offset = 0.0f;  // offset in world units
    std::vector<float> t;       // sample distances from the apex, increasing, < radius
    std::vector<int> level;     // the level each sample's cone diameter picks
    std::vector<float> length;  // the segment each sample stands for, in voxels of that level: 1 but the last
};

// Segments one voxel of their level long tile [0, radius] (Crassin et al. 2011 step by the
// diameter; the level's voxel is the diameter at the segment's start rounded down to a power of
// two voxels, so one voxel is the longest step that cannot pass over a one-voxel slab of the
// level: the step's component along any axis is at most one voxel), the last one cut at the
// radius; each is sampled at its midpoint.
void build_march(ConeTable& table, float s) {
    constexpr int kTop = 30;
    int cone_level = 0;
    for (float u = 0.0f; u < table.radius;) {
        const float diameter = 2.0f * u * table.tan_half;
        while (cone_level < kTop && diameter >= float(2 << cone_level) * s) ++cone_level;
        const float cell = float(1 << cone_level) * s, length = std::min(cell, table.radius - u);
        table.t.push_back(u + 0.5f * length);
        table.level.push_back(cone_level);
        table.length.push_back(length == cell ? 1.0f : length / cell);
        u += length;
    }
}

ConeTable cone_table(const VoxelGrid& grid, const ConeSettings& s) {
    if (s.cones < 1 || s.cones > 1024) throw UsageError("voxel AO: cones must be in 1..1024, not " + std::to_string(s.cones));
    if (!(s.radius > 0.0f) || !std::isfinite(s.radius))
        throw UsageError("voxel AO: the radius must be positive and finite, not " + std::to_string(s.radius));
    if (!(s.half_angle >= 0.0f && s.half_angle < 1.5f))
        throw UsageError("voxel AO: the cone half angle must be in [0, 1.5) radians, not " + std::to_string(s.half_angle));
    if (!(s.start_offset >= 0.0f && s.start_offset <= 16.0f))
        throw UsageError("voxel AO: the start offset must be in [0, 16] voxels, not " + std::to_string(s.start_offset));
    ConeTable t;
    const int k = s.cones;
    for (int i = 0; i < k; ++i) {
        const float r = std::sqrt((float(i) + 0.5f) / float(k)), phi = float(i) * kGoldenAngle;
        t.directions.push_back({r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - r * r))});
    }
    // Default aperture: a cone of solid angle 2 pi / K, 2 pi (1 - cos a) = 2 pi / K.
    const float half = s.half_angle > 0.0f ? s.half_angle : std::acos(1.0f - 1.0f / float(k));
    t.tan_half = std::min(std::tan(half), 64.0f);
    t.radius = s.radius;
    t.offset = s.start_offset * float(grid.voxel_size());
    build_march(t, float(grid.voxel_size()));
    return t;
}

// A box of level-0 voxel space known to hold nothing, up to the level it was found at: a sample
// inside it at that level or a finer one reads 0 without a lookup (the same value, so the same bits).
struct EmptyBox {
    vec3 lo{0.0f}, hi{-1.0f};
    int level = -1;
    // Whether the box holds every point within `reach` (per axis) of g, read at level m.
    bool holds(vec3 g, int m, float reach) const {
        return m <= level && g.x - reach >= lo.x && g.y - reach >= lo.y && g.z - reach >= lo.z && g.x + reach < hi.x &&
               g.y + reach < hi.y && g.z + reach < hi.z;
    }
};

// The coverage at level m of the voxel holding g (level-0 voxel units, inside the grid); when it
// is 0, `empty` becomes the coarsest empty voxel above it up to `coarsest`, the coarsest level
// the cone will read (one lookup per level climbed, paid back by the samples it skips).
// Whether level m's voxel (x, y, z), inside the grid, is empty: one load from the dense counts
// where they are.
bool empty_voxel(const VoxelGrid& grid, int m, int x, int y, int z) {
    if (const uint8_t* counts = grid.area_counts(m)) {
        const size_t px = size_t(grid.level_size(m, 0)) + 2, py = size_t(grid.level_size(m, 1)) + 2;
        return counts[size_t(x + 1) + px * (size_t(y + 1) + py * size_t(z + 1))] == 0;
    }
    return grid.coverage(m, x, y, z) == 0.0f;
}

float sample_coverage(const VoxelGrid& grid, vec3 g, int m, int coarsest, EmptyBox& empty) {
    const int ix = int(g.x), iy = int(g.y), iz = int(g.z);
    const float alpha = grid.coverage(m, ix >> m, iy >> m, iz >> m);
    if (alpha > 0.0f) return alpha;
    int level = m;
    while (level < coarsest && empty_voxel(grid, level + 1, ix >> (level + 1), iy >> (level + 1), iz >> (level + 1))) ++level;
    const float cell = float(1 << level);
    empty.lo = vec3(float((ix >> level) << level), float((iy >> level) << level), float((iz >> level) << level));
    empty.hi = empty.lo + cell;
    empty.level = level;
    return 0.0f;
}

// A coarse level's opacity at g (level-0 voxel units), trilinear over the 8 level-m voxels whose
// centres surround it (Crassin et al. 2011 filter the same way), each read as area: a surface's
// conservative voxels form a layer about one voxel thick, so the fraction of a level-m voxel's
// cross-section they shadow is their count over the 4^m voxels of a cross-section, coverage x 2^m,
// at most 1 (a full crossing stops everything through the voxel). The volume fraction, 2^-m of
// that for a one-voxel wall, is what let wide cones see through thin walls. When all 8 are 0 the
// footprint becomes `empty`.
// The 8 voxels' areas from the dense counts (one load each, no bounds test: the padding holds the
// footprint of any g inside the grid) or, without them, from coverage(): the same floats (both
// are a small integer over a power of two), so the same bits.
void footprint_areas(const VoxelGrid& grid, int m, int x0, int y0, int z0, float (&area)[8]) {
    const float cell = float(1 << m);
    if (const uint8_t* counts = grid.area_counts(m)) {
        const size_t px = size_t(grid.level_size(m, 0)) + 2, py = size_t(grid.level_size(m, 1)) + 2;
        const uint8_t* c = counts + size_t(x0 + 1) + px * (size_t(y0 + 1) + py * size_t(z0 + 1));
        const float per_area = 1.0f / (cell * cell);
        for (int k = 0; k < 8; ++k) area[k] = float(c[size_t(k & 1) + px * (size_t(k >> 1 & 1) + py * size_t(k >> 2))]) * per_area;
        return;
    }
    for (int k = 0; k < 8; ++k) area[k] = std::min(1.0f, grid.coverage(m, x0 + (k & 1), y0 + (k >> 1 & 1), z0 + (k >> 2)) * cell);
}

float trilinear_area(const VoxelGrid& grid, vec3 g, int m, EmptyBox& empty) {
    const float cell = float(1 << m);
    const vec3 c = g / cell - 0.5f, base = glm::floor(c), f = c - base;
    const int x0 = int(base.x), y0 = int(base.y), z0 = int(base.z);
    float area[8];
    footprint_areas(grid, m, x0, y0, z0, area);
    float sum = 0.0f;
    bool any = false;
    for (int k = 0; k < 8; ++k) {
        if (area[k] == 0.0f) continue;
        any = true;
        const int dx = k & 1, dy = k >> 1 & 1, dz = k >> 2;
        const float w = (dx ? f.x : 1.0f - f.x) * (dy ? f.y : 1.0f - f.y) * (dz ? f.z : 1.0f - f.z);
        sum += w * area[k];
    }
    if (!any) {
        empty.lo = base * cell;
        empty.hi = empty.lo + 2.0f * cell;
        empty.level = m;
    }
    return std::min(1.0f, sum);
}

// Opacity one cone gathers from point p (grid-relative) with normal n along unit w: front to back,
// transmittance T <- T (1 - alpha)^(step / voxel) (Crassin's correction for a step longer than
// the voxel read: 2^(cone level - read level) here, so repeated squaring, no pow).
float trace_cone(const VoxelGrid& grid, const ConeTable& table, vec3 p, vec3 n, vec3 w, const float* gate, EmptyBox& empty) {
    const float s = float(grid.voxel_size()), inv_s = 1.0f / s;
    const float rise = glm::dot(w, n);
    const vec3 apex = (p + n * table.offset) * inv_s, dir = w * inv_s;  // in level-0 voxels
    const vec3 bound(float(grid.size(0)), float(grid.size(1)), float(grid.size(2)));
    const int top = grid.levels() - 1, coarsest = table.t.empty() ? 0 : std::min(table.level.back(), top);
    bool entered = false;
    float transmittance = 1.0f;
    // The samples too low for any level (about half of them, near the apex) form a prefix: the
    // first test of the loop below, without the rest.
    size_t i = 0;
    while (i < table.t.size() && !(table.offset + table.t[i] * rise > gate[0])) ++i;
    for (; i < table.t.size() && transmittance > 0.0f; ++i) {
        const float t = table.t[i];
        const float h = table.offset + t * rise;  // height above the tangent plane
        const int cone_level = std::min(table.level[i], top);
        int m = cone_level;
        while (m > 0 && !(h > gate[m])) --m;
        if (m == 0 && !(h > gate[0])) continue;
        const vec3 g = apex + dir * t;
        // Outside the grid nothing is; the cone's axis meets the grid's box in one interval.
        if (!(g.x >= 0.0f && g.y >= 0.0f && g.z >= 0.0f && g.x < bound.x && g.y < bound.y && g.z < bound.z)) {
            if (entered) break;
            continue;
        }
        entered = true;
        if (empty.holds(g, m, m == 0 ? 0.0f : 0.5f * float(1 << m))) continue;
        const float alpha = m == 0 ? sample_coverage(grid, g, 0, coarsest, empty) : trilinear_area(grid, g, m, empty);
        if (alpha > 0.0f) {
            float q = 1.0f - alpha;
            for (int k = m; k < cone_level; ++k) q *= q;
            transmittance *= table.length[i] == 1.0f ? q : std::pow(q, table.length[i]);
        }
    }
    return clamp01(1.0f - transmittance);
}

float trace_point(const VoxelGrid& grid, const ConeTable& table, vec3 p, vec3 normal) {
    if (!all_finite(p) || !all_finite(normal)) return 0.0f;
    const float len = glm::length(normal);
    if (!(len > 0.0f) || !std::isfinite(len)) return 0.0f;
    const vec3 n = normal / len;
    vec3 tx, ty;
    orthonormal_basis(n, tx, ty);
    const float l1n = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    // The height above the tangent plane a sample needs to read level m: level m >= 1 reads a
    // trilinear footprint reaching 1.5 of its voxels from the sample, level 0 the one voxel holding
    // it (see the file's head: the surface's own voxels stay out).
    float gate[32];
    const float s = float(grid.voxel_size());
    gate[0] = l1n * 2.0f * s;
    for (int m = 1; m < grid.levels() && m < 32; ++m) gate[m] = l1n * (1.5f * float(1 << m) + 1.0f) * s;
    float sum = 0.0f;
    EmptyBox empty;  // a property of the grid, so one cone's find serves the pixel's other cones
    for (const vec3& d : table.directions) sum += trace_cone(grid, table, p, n, tx * d.x + ty * d.y + n * d.z, gate, empty);
    return clamp01(sum / float(table.directions.size()));
}
}  // namespace

float cone_trace_ao(const VoxelGrid& grid, vec3 point, vec3 normal, const ConeSettings& settings) {
    return trace_point(grid, cone_table(grid, settings), point, normal);
}

void cone_trace_ao_plane(const VoxelGrid& grid, const View& view, const Plane<float>& depth,
                         const Plane<float> (&normal)[3], const ConeSettings& settings, const TileRect& window,
                         Plane<float>& ao) {
    for (const Plane<float>& c : normal)
        if (c.width != depth.width || c.height != depth.height)
            throw UsageError("voxel AO: the normal planes are not the depth plane's size");
    if (window.x0 < 0 || window.y0 < 0 || window.x1 > depth.width || window.y1 > depth.height || window.x0 > window.x1 ||
        window.y0 > window.y1)
        throw UsageError("voxel AO: the pixel window is not inside the planes");
    const ConeTable table = cone_table(grid, settings);
    if (ao.width != depth.width || ao.height != depth.height) ao = Plane<float>(depth.width, depth.height, 0.0f);
    const TileGrid tiles(window.x1 - window.x0, window.y1 - window.y0);
    parallel_for_tiles(tiles, [&](const TileRect& r, int) {
        for (int y = window.y0 + r.y0; y < window.y0 + r.y1; ++y)
            for (int x = window.x0 + r.x0; x < window.x0 + r.x1; ++x) {
                const float z = depth.at(x, y);
                float o = 0.0f;
                if (std::isfinite(z) && z < view.zfar) {
                    // The pixel's point as every screen pass reconstructs it, then grid-relative.
                    const vec3 v = view.unproject(float(x) + 0.5f, float(y) + 0.5f, z);
                    const vec3 eye_relative = view.right * v.x + view.up * v.y + view.forward * v.z;
                    const vec3 n(normal[0].at(x, y), normal[1].at(x, y), normal[2].at(x, y));
                    o = trace_point(grid, table, grid.relative(eye_relative, view.eye), n);
                }
                ao.at(x, y) = o;
            }
    });
}
}  // namespace obscura
