// Cone-traced AO (voxel.h; Crassin et al. 2011, section 4, with AO as the cones' accumulated
// opacity). The estimate of O(p, n) = 1/pi Integral V_d (n . w) dw:
//  * Directions: Malley's method. Cosine-weighted directions are uniform in area on the unit disk
//    under the hemisphere, so K points of a stratified disk set (Vogel's golden-angle spiral,
//    r_i = sqrt((i + 1/2) / K), phi_i = i * golden angle) lifted to the hemisphere carry equal
//    weight 1/K: O ~ 1/K sum_i a_i, a_i the opacity cone i gathers within d.
//  * Each cone marches from its apex p + offset n (offset = start_offset voxels) in steps of half
//    the voxel of the mip level its diameter 2 t tan(half_angle) picks (the finest level whose
//    voxel is no larger), accumulating front to back a <- a + (1 - a) alpha', with the coverage
//    alpha corrected to the step (alpha' = 1 - (1 - alpha)^(step / voxel) = 1 - sqrt(1 - alpha)).
//  * A sample's lookup voxel must not hold the surface's own voxels: those lie within L1(n) s of
//    the tangent plane (a conservative voxel touches it), and a level-m voxel reaches L1(n) 2^m s
//    from the sample, so a sample h above the tangent plane reads level m only when
//    h > L1(n) (2^m + 1) s, a coarser level giving way to a finer one, and none to no sample. The
//    part of a cone below the tangent plane is outside the hemisphere, so this drops no term of
//    the integral; it is what makes an open floor exactly 0.
#include <cmath>
#include <vector>

#include "core/error.h"
#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr float kGoldenAngle = 2.39996322972865332f;  // pi (3 - sqrt 5)

// A settings' cones in the tangent frame (z = normal), and what every march needs.
struct ConeTable {
    std::vector<vec3> directions;
    float tan_half = 0.0f, radius = 0.0f, offset = 0.0f;  // offset in world units
};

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
    return t;
}

// Opacity one cone gathers from point p (grid-relative) with normal n along unit w.
float trace_cone(const VoxelGrid& grid, const ConeTable& table, vec3 p, vec3 n, vec3 w, float l1n) {
    const float s = float(grid.voxel_size()), inv_s = 1.0f / s;
    const float rise = glm::dot(w, n);
    const int top = grid.levels() - 1;
    float a = 0.0f;
    int cone_level = 0;  // the finest level whose voxel is no larger than the diameter: grows with t
    for (float t = 0.5f * s; t <= table.radius && a < 1.0f;) {
        const vec3 x = p + n * table.offset + w * t;
        const float h = table.offset + t * rise;  // height above the tangent plane
        const float diameter = 2.0f * t * table.tan_half;
        while (cone_level < top && diameter >= float(2 << cone_level) * s) ++cone_level;
        int m = cone_level;
        while (m > 0 && !(h > l1n * float((1 << m) + 1) * s)) --m;
        const float cell = float(1 << m) * s;
        if (h > l1n * float((1 << m) + 1) * s) {
            const vec3 g = x * (inv_s / float(1 << m));
            if (g.x >= 0.0f && g.y >= 0.0f && g.z >= 0.0f && g.x < 1e9f && g.y < 1e9f && g.z < 1e9f) {
                const float alpha = grid.coverage(m, int(g.x), int(g.y), int(g.z));
                if (alpha > 0.0f) a += (1.0f - a) * (1.0f - std::sqrt(1.0f - alpha));
            }
        }
        t += 0.5f * cell;
    }
    return std::min(a, 1.0f);
}

float trace_point(const VoxelGrid& grid, const ConeTable& table, vec3 p, vec3 normal) {
    if (!all_finite(p) || !all_finite(normal)) return 0.0f;
    const float len = glm::length(normal);
    if (!(len > 0.0f) || !std::isfinite(len)) return 0.0f;
    const vec3 n = normal / len;
    vec3 tx, ty;
    orthonormal_basis(n, tx, ty);
    const float l1n = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    float sum = 0.0f;
    for (const vec3& d : table.directions) sum += trace_cone(grid, table, p, n, tx * d.x + ty * d.y + n * d.z, l1n);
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
