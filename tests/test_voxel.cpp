// voxel/: the conservative voxelisation against sets computed here from closed forms, its
// watertightness, the coverage pyramid's definition, cone-traced AO against the open floor (0) and
// the floor-and-wall corner's closed form, thread-count independence and the edges (far from the
// origin, millimetre scale, one triangle, degenerate triangles, past the budget).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <queue>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "ao_test_support.h"
#include "core/error.h"
#include "scene/scene.h"
#include "test_support.h"
#include "voxel/voxel.h"
#include "voxel_test_support.h"

namespace obscura {
namespace {
using testing::spheres_without_floor;
using testing::triangles_scene;
using testing::wall_occlusion;

// The closed box [lo, hi] as 12 outward triangles.
Scene box_scene(dvec3 lo, dvec3 hi) {
    Scene s;
    s.materials.push_back(Material{});
    std::vector<dvec3> p;
    for (int i = 0; i < 8; ++i) p.push_back({i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z});
    const std::vector<uint32_t> idx = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                       2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    append_mesh(s, p, {}, {}, idx, 0, 0);
    return s;
}

// World bounds of level-0 voxel i along an axis.
double voxel_lo(const VoxelGrid& g, int axis, int i) { return g.origin()[axis] + g.voxel_size() * i; }
double voxel_hi(const VoxelGrid& g, int axis, int i) { return g.origin()[axis] + g.voxel_size() * (i + 1); }

template <class Predicate>
void expect_occupancy(const VoxelGrid& g, Predicate expected, long long& count) {
    count = 0;
    long long wrong = 0;
    for (int z = 0; z < g.size(2); ++z)
        for (int y = 0; y < g.size(1); ++y)
            for (int x = 0; x < g.size(0); ++x) {
                const bool want = expected(x, y, z);
                count += want;
                if (g.occupied(x, y, z) != want && ++wrong <= 5)
                    ADD_FAILURE() << "voxel (" << x << ", " << y << ", " << z << "): occupied " << g.occupied(x, y, z)
                                  << ", expected " << want;
            }
    EXPECT_EQ(wrong, 0);
}

TEST(Voxelize, AxisAlignedBoxIsExactlyItsSurfaceVoxels) {
    const dvec3 lo(0.13, 0.27, 0.41), hi(1.71, 1.33, 1.09);
    const VoxelGrid g = build_voxel_grid(box_scene(lo, hi), {0.1});
    // A closed voxel V touches the box's surface iff it touches the closed box and is not inside
    // its open interior (V is connected).
    long long count;
    expect_occupancy(g, [&](int x, int y, int z) {
        const int i[3] = {x, y, z};
        bool touches = true, inside = true;
        for (int a = 0; a < 3; ++a) {
            touches = touches && voxel_lo(g, a, i[a]) <= hi[a] && voxel_hi(g, a, i[a]) >= lo[a];
            inside = inside && voxel_lo(g, a, i[a]) > lo[a] && voxel_hi(g, a, i[a]) < hi[a];
        }
        return touches && !inside;
    }, count);
    EXPECT_GT(count, 600);
}

TEST(Voxelize, TiltedPlaneIsExactlyTheVoxelsItCrosses) {
    // A rectangle tilted about x: y - 0.61 z = c, corners P = (y0, z1), Q = (y1, z0) in (y, z), so
    // it is the plane inside its own bounding box [x0, x1] x [y0, y1] x [z0, z1], and a voxel
    // touches it iff the voxel touches that box and the plane (its corners' signed distances
    // change sign or touch). For the diagonal of an axis-aligned rectangle and an axis-aligned
    // square both conditions together are also sufficient: a square holding a point of the line
    // past the corner P and a point of the rectangle holds P.
    const double x0 = 0.05, x1 = 2.93, z0 = -0.2, z1 = 1.87, slope = 0.61, y0 = 0.3, y1 = y0 + slope * (z1 - z0);
    const dvec3 a(x0, y0, z0 + (z1 - z0)), b(x1, y0, z1), c(x1, y1, z0), d(x0, y1, z0);
    // y = y0 + slope (z1 - z): P = (y0, z1), Q = (y1, z0).
    const VoxelGrid g = build_voxel_grid(triangles_scene({a, b, c, a, c, d}), {0.07});
    auto signed_distance = [&](double y, double z) { return (y - y0) + slope * (z - z1); };
    long long count;
    expect_occupancy(g, [&](int x, int y, int z) {
        const int i[3] = {x, y, z};
        const dvec3 blo(x0, y0, z0), bhi(x1, y1, z1);
        for (int k = 0; k < 3; ++k)
            if (voxel_lo(g, k, i[k]) > bhi[k] || voxel_hi(g, k, i[k]) < blo[k]) return false;
        double lo = 1e300, hi = -1e300;
        for (int corner = 0; corner < 4; ++corner) {
            const double dist = signed_distance(corner & 1 ? voxel_hi(g, 1, y) : voxel_lo(g, 1, y),
                                                corner & 2 ? voxel_hi(g, 2, z) : voxel_lo(g, 2, z));
            lo = std::min(lo, dist);
            hi = std::max(hi, dist);
        }
        return lo <= 0.0 && hi >= 0.0;
    }, count);
    EXPECT_GT(count, 1000);
}

// Empty voxels 6-connected to the grid's boundary; a closed surface's inside must not be among them.
std::vector<char> outside_flood(const VoxelGrid& g) {
    const int nx = g.size(0), ny = g.size(1), nz = g.size(2);
    std::vector<char> out(size_t(nx) * ny * nz, 0);
    std::queue<std::array<int, 3>> q;
    auto push = [&](int x, int y, int z) {
        if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) return;
        char& o = out[size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * size_t(z))];
        if (o || g.occupied(x, y, z)) return;
        o = 1;
        q.push({x, y, z});
    };
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x)
                if (x == 0 || y == 0 || z == 0 || x == nx - 1 || y == ny - 1 || z == nz - 1) push(x, y, z);
    while (!q.empty()) {
        auto [x, y, z] = q.front();
        q.pop();
        push(x + 1, y, z), push(x - 1, y, z), push(x, y + 1, z), push(x, y - 1, z), push(x, y, z + 1), push(x, y, z - 1);
    }
    return out;
}

TEST(Voxelize, ClosedSphereIsWatertight) {
    // builtin:spheres' sphere: its bounds give the centre and radius; every
    // voxel whose centre is well inside (0.9 r, inside the inscribed polyhedron) must be cut off
    // from the outside by occupied voxels, so no axis-aligned walk (or any 6-connected path) leaks.
    const Scene scene = spheres_without_floor("spheres?n=1&seg=24");
    dvec3 slo, shi;
    scene.bounds(slo, shi);
    for (double s : {0.05, 0.013}) {
        const VoxelGrid g = build_voxel_grid(scene, {s});
        const std::vector<char> out = outside_flood(g);
        const dvec3 centre = 0.5 * (slo + shi);
        const double r = 0.5 * (shi.x - slo.x);
        long long inside = 0, leaked = 0;
        for (int z = 0; z < g.size(2); ++z)
            for (int y = 0; y < g.size(1); ++y)
                for (int x = 0; x < g.size(0); ++x) {
                    const dvec3 c(voxel_lo(g, 0, x) + 0.5 * s, voxel_lo(g, 1, y) + 0.5 * s, voxel_lo(g, 2, z) + 0.5 * s);
                    if (glm::length(c - centre) >= 0.9 * r) continue;
                    ++inside;
                    leaked += out[size_t(x) + size_t(g.size(0)) * (size_t(y) + size_t(g.size(1)) * size_t(z))];
                }
        EXPECT_GT(inside, 20) << "voxel size " << s;
        EXPECT_EQ(leaked, 0) << "voxel size " << s;
    }
}

TEST(Voxelize, ClosedBoxIsWatertight) {
    const VoxelGrid g = build_voxel_grid(box_scene({-0.31, 0.02, 0.5}, {0.77, 0.9, 1.23}), {0.04});
    const std::vector<char> out = outside_flood(g);
    long long inside = 0, leaked = 0;
    for (int z = 0; z < g.size(2); ++z)
        for (int y = 0; y < g.size(1); ++y)
            for (int x = 0; x < g.size(0); ++x)
                if (!g.occupied(x, y, z) && x > 3 && y > 3 && z > 3 && x < g.size(0) - 8 && y < g.size(1) - 8 &&
                    z < g.size(2) - 8 && voxel_hi(g, 0, x) < 0.77 && voxel_hi(g, 1, y) < 0.9 && voxel_hi(g, 2, z) < 1.23) {
                    ++inside;
                    leaked += out[size_t(x) + size_t(g.size(0)) * (size_t(y) + size_t(g.size(1)) * size_t(z))];
                }
    EXPECT_GT(inside, 1000);
    EXPECT_EQ(leaked, 0);
}

TEST(VoxelMips, EachLevelIsTheMeanOfItsChildren) {
    const VoxelGrid g = build_voxel_grid(make_builtin("cornell"), {0.05});
    ASSERT_GE(g.levels(), 5);
    for (int z = 0; z < g.size(2); ++z)
        for (int y = 0; y < g.size(1); ++y)
            for (int x = 0; x < g.size(0); ++x) ASSERT_EQ(g.coverage(0, x, y, z), g.occupied(x, y, z) ? 1.0f : 0.0f);
    for (int level = 1; level < g.levels(); ++level) {
        double total = 0.0;
        for (int z = 0; z < g.level_size(level, 2); ++z)
            for (int y = 0; y < g.level_size(level, 1); ++y)
                for (int x = 0; x < g.level_size(level, 0); ++x) {
                    double sum = 0.0;
                    for (int c = 0; c < 8; ++c) sum += g.coverage(level - 1, 2 * x + (c & 1), 2 * y + (c >> 1 & 1), 2 * z + (c >> 2));
                    ASSERT_EQ(double(g.coverage(level, x, y, z)), sum / 8.0) << "level " << level;
                    total += g.coverage(level, x, y, z);
                }
        (void)total;
    }
    // The top level is one voxel: the occupied fraction of the whole (power-of-two padded) grid.
    const int top = g.levels() - 1;
    ASSERT_EQ(g.level_size(top, 0) * g.level_size(top, 1) * g.level_size(top, 2), 1);
    long long occupied = 0;
    for (int z = 0; z < g.size(2); ++z)
        for (int y = 0; y < g.size(1); ++y)
            for (int x = 0; x < g.size(0); ++x) occupied += g.occupied(x, y, z);
    EXPECT_EQ(double(g.coverage(top, 0, 0, 0)), double(occupied) / std::pow(8.0, top));
}

TEST(VoxelMips, AreaCountsAreTheOccupiedVoxelsOfEachBlockUpToACrossSection) {
    // A floor or wall at a voxel's centre is one layer thick, so a level-m voxel it fully crosses
    // holds exactly 4^m occupied voxels: area 1 (docs/ao.md); where floor and wall meet a block
    // holds more, and its count stops at 4^m; each dense count is min(occupied in the block, 4^m),
    // and the padding ring is 0.
    const VoxelGrid g = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.1});
    for (int level = 1; level <= 3; ++level) {
        const uint8_t* counts = g.area_counts(level);
        ASSERT_NE(counts, nullptr);
        const int nx = g.level_size(level, 0), ny = g.level_size(level, 1), nz = g.level_size(level, 2), side = 1 << level;
        const size_t px = size_t(nx) + 2, py = size_t(ny) + 2;
        long long full = 0, capped = 0;
        for (int z = -1; z <= nz; ++z)
            for (int y = -1; y <= ny; ++y)
                for (int x = -1; x <= nx; ++x) {
                    int occupied = 0;
                    for (int c = 0; c < side * side * side; ++c)
                        occupied += g.occupied(x * side + c % side, y * side + c / side % side, z * side + c / (side * side));
                    const int want = std::min(occupied, side * side);
                    full += want == side * side;
                    capped += occupied > side * side;
                    ASSERT_EQ(int(counts[size_t(x + 1) + px * (size_t(y + 1) + py * size_t(z + 1))]), want)
                        << "level " << level << " voxel " << x << ", " << y << ", " << z;
                }
        // The floor's and the wall's 3 m at 0.1 cross most level-m voxels of their interiors fully.
        EXPECT_GE(full, 2 * (30 / side - 2) * (30 / side - 2)) << "level " << level;
        // A corner block holds 2^m (2^(m+1) - 3) occupied voxels (the floor's and the wall's layers,
        // their shared row once): 2 at level 1, more than 4^m from level 2 on.
        if (level >= 2) {
            EXPECT_GT(capped, 0) << "level " << level;
        }
    }
}

// ---- Cone-traced AO ----------------------------------------------------------------------------
// A point given in world coordinates, made relative to the grid's origin in double.
vec3 grid_point(const VoxelGrid& g, dvec3 world) { return vec3(world - g.origin()); }

TEST(ConeTrace, OpenFloorIsExactlyZero) {
    const VoxelGrid g = build_voxel_grid(make_builtin("plane?size=5"), {default_voxel_size(1.0)});
    for (int cones : {1, 4, 16, 64})
        for (float half : {0.0f, 0.2f, 0.6f, 1.2f})
            for (float offset : {0.0f, 1.0f}) {
                const ConeSettings cs{1.0f, cones, half, offset};
                for (double x : {-2.0, -0.37, 0.0, 0.61, 1.93})
                    for (double z : {-1.7, 0.0, 0.29, 2.2}) {
                        EXPECT_EQ(cone_trace_ao(g, grid_point(g, {x, 0.0, z}), {0, 1, 0}, cs), 0.0f)
                            << cones << " cones, half angle " << half;
                    }
            }
}

TEST(ConeTrace, OpenTiltedFloorIsExactlyZero) {
    // The tilted rectangle of the voxelisation test, traced from points on it along its normal.
    const double slope = 0.61, y0 = 0.3, z1 = 4.0;
    const Scene s = triangles_scene({{-4, y0, z1}, {4, y0, z1}, {4, y0 + slope * 8, -4}, {-4, y0, z1}, {4, y0 + slope * 8, -4},
                                     {-4, y0 + slope * 8, -4}});
    const VoxelGrid g = build_voxel_grid(s, {default_voxel_size(1.0)});
    const vec3 n = glm::normalize(vec3(0.0f, 1.0f, float(slope)));
    for (double x : {-1.3, 0.0, 0.77})
        for (double z : {-1.5, 0.2, 1.9}) {
            const dvec3 p(x, y0 + slope * (z1 - z), z);
            EXPECT_EQ(cone_trace_ao(g, grid_point(g, p), n, {1.0f, 16}), 0.0f) << x << " " << z;
        }
}

// The floor-and-wall corner (builtin:wall, the wall at z = 0, the floor z >= 0): the floor point at
// distance h from the wall against (acos c - c sqrt(1 - c^2)) / pi, c = h / d. The derivation
// (Nusselt's analog, ao_test_support.h's wall_occlusion): cosine-weighted directions are uniform on
// the unit disk they project to; a direction reaches the wall within d iff its component towards
// the wall is at least c, a circular segment of area acos c - c sqrt(1 - c^2) out of pi.
//
// The cones here are narrow (half angle 0.03: diameter 0.06 d < s at the far end), so every sample
// reads level 0 and a cone is a ray through the voxels: no coarse-level leak (docs/ao.md). The
// tolerance, from the voxel size s = d / 32 and the K = 1024 directions:
//  * the conservative wall reaches up to s nearer (c moves by s / d) and the last sample may fall
//    s / 2 short of d: O moves by at most |dO/dc| = (2 / pi) sqrt(1 - c^2) <= 2 / pi times s / d;
//  * samples within L1(n) (2^0 + 1) s = 2 s of the floor are dropped: a direction whose wall hit is
//    lower than 2 s has tan(elevation) < x = 2 s / h, a rim of the disk of 1 - rho^2 < x^2 over the
//    segment's arc of 2 acos c: at most acos(c) x^2 / pi of O;
//  * K equal-area strata (the spiral's), one direction each, estimate the segment's area up to the
//    strata its boundary (chord 2 sqrt(1 - c^2) and arc 2 acos c) cuts: about length / sqrt(pi K).
TEST(ConeTrace, FloorAndWallCornerMatchesTheClosedForm) {
    const double d = 1.0;
    const VoxelGrid g = build_voxel_grid(make_builtin("wall?H=3&size=3"), {d / 32});
    const double s = g.voxel_size();
    const int k = 1024;
    for (double h : {0.25, 0.4, 0.55, 0.7, 0.85, 1.1}) {
        const double c = std::min(1.0, h / d), x = 2.0 * s / h;
        const double boundary = 2.0 * std::sqrt(1.0 - c * c) + 2.0 * std::acos(c);
        const double tolerance = 2.0 / M_PI * s / d + std::acos(c) * x * x / M_PI + boundary / std::sqrt(M_PI * k);
        const float o = cone_trace_ao(g, grid_point(g, {0.1, 0.0, h}), {0, 1, 0}, {float(d), k, 0.03f, 1.0f});
        EXPECT_NEAR(o, wall_occlusion(h, d), tolerance) << "h = " << h;
    }
}

// Depth and normals of builtin:wall's two planes (analytic, ao_test_support.h) from a camera in
// front of the corner, eye offset by `shift`.
testing::Synthetic corner_view(dvec3 shift = dvec3(0.0), int w = 96, int h = 64) {
    const View view = testing::look_at(shift + dvec3(0.3, 1.2, 2.4), shift + dvec3(0.0, 0.0, 0.4), w, h);
    std::vector<testing::Prim> prims = {testing::Prim{testing::Prim::Plane, shift, dvec3(0, 1, 0)},
                                        testing::Prim{testing::Prim::Plane, shift, dvec3(0, 0, 1)}};
    testing::Synthetic s = testing::render(view, prims);
    s.view.zfar = 1e30f;
    return s;
}

Scene shifted(Scene s, dvec3 shift) {
    for (dvec3& p : s.positions) p += shift;
    return s;
}

TEST(ConeTrace, PlaneFormIsThePointFormPerPixel) {
    const VoxelGrid g = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.125});
    const testing::Synthetic sy = corner_view();
    Plane<float> ao;
    const ConeSettings cs{1.0f, 16};
    cone_trace_ao_plane(g, sy.view, sy.gb.depth, sy.gb.normal, cs, {0, 0, sy.view.width, sy.view.height}, ao);
    int covered = 0, occluded = 0;
    for (int y = 0; y < sy.view.height; ++y)
        for (int x = 0; x < sy.view.width; ++x) {
            const float z = sy.gb.depth.at(x, y);
            if (!(z < 1e29f)) {
                EXPECT_EQ(ao.at(x, y), 0.0f);
                continue;
            }
            ++covered;
            const vec3 v = sy.view.unproject(x + 0.5f, y + 0.5f, z);
            const vec3 rel = sy.view.right * v.x + sy.view.up * v.y + sy.view.forward * v.z;
            const vec3 n(sy.gb.normal[0].at(x, y), sy.gb.normal[1].at(x, y), sy.gb.normal[2].at(x, y));
            ASSERT_EQ(ao.at(x, y), cone_trace_ao(g, g.relative(rel, sy.view.eye), n, cs));
            occluded += ao.at(x, y) > 0.05f;
        }
    EXPECT_GT(covered, 4000);
    EXPECT_GT(occluded, 200);
    // A window writes only its pixels.
    Plane<float> part(sy.view.width, sy.view.height, -1.0f);
    cone_trace_ao_plane(g, sy.view, sy.gb.depth, sy.gb.normal, cs, {10, 5, 70, 41}, part);
    for (int y = 0; y < sy.view.height; ++y)
        for (int x = 0; x < sy.view.width; ++x)
            EXPECT_EQ(part.at(x, y), x >= 10 && x < 70 && y >= 5 && y < 41 ? ao.at(x, y) : -1.0f);
}

TEST(ConeTrace, AnOccluderOffScreenIsSeen) {
    // The camera stands on the floor's side of the wall, looking away from it: the wall is behind
    // the camera, in no pixel, yet the floor pixels near it read its occlusion, as the point form
    // does (the grid holds the whole scene; a depth buffer of this view would hold only the floor).
    const VoxelGrid g = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.125});
    const View view = testing::look_at({0.0, 0.8, 0.02}, {0.0, 0.0, 0.6}, 64, 48);
    const testing::Synthetic sy = testing::render(view, {testing::floor_plane()});
    Plane<float> ao;
    cone_trace_ao_plane(g, view, sy.gb.depth, sy.gb.normal, {1.0f, 16}, {0, 0, 64, 48}, ao);
    int near_wall = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            const float z = sy.gb.depth.at(x, y);
            if (!(z < 1e29f)) continue;
            const vec3 v = view.unproject(x + 0.5f, y + 0.5f, z);
            const dvec3 world = view.eye + dvec3(view.right * v.x + view.up * v.y + view.forward * v.z);
            if (world.z > 0.05 && world.z < 0.4) {
                ++near_wall;
                EXPECT_GT(ao.at(x, y), 0.5f * float(wall_occlusion(world.z, 1.0))) << x << ", " << y;
            }
            if (world.z > 1.2) {
                EXPECT_EQ(ao.at(x, y), 0.0f);  // beyond the radius from the wall: open floor
            }
        }
    EXPECT_GT(near_wall, 20);
}

// Every level's every voxel, as float bits, and the brick count: the grid's whole content.
std::vector<uint32_t> grid_bits(const VoxelGrid& g) {
    std::vector<uint32_t> bits = {uint32_t(g.brick_count())};
    for (int level = 0; level < g.levels(); ++level)
        for (int z = 0; z < g.level_size(level, 2); ++z)
            for (int y = 0; y < g.level_size(level, 1); ++y)
                for (int x = 0; x < g.level_size(level, 0); ++x) {
                    const float c = g.coverage(level, x, y, z);
                    uint32_t b;
                    std::memcpy(&b, &c, sizeof b);
                    bits.push_back(b);
                }
    return bits;
}

TEST(VoxelDeterminism, OneThreeAndSixteenThreadsGiveTheSameBits) {
    const Scene scene = spheres_without_floor("spheres?n=4&seg=16");
    const testing::Synthetic sy = corner_view();
    const VoxelGrid corner = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.1});
    std::vector<uint32_t> first_grid;
    Plane<float> first_ao;
    for (int threads : {1, 3, 16}) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        const std::vector<uint32_t> bits = grid_bits(build_voxel_grid(scene, {0.05}));
        Plane<float> ao;
        cone_trace_ao_plane(corner, sy.view, sy.gb.depth, sy.gb.normal, {1.0f, 8}, {0, 0, sy.view.width, sy.view.height}, ao);
        if (first_grid.empty()) {
            first_grid = bits;
            first_ao = ao;
            continue;
        }
        EXPECT_TRUE(bits == first_grid) << threads << " threads";
        EXPECT_TRUE(testing::same_bits(ao, first_ao)) << threads << " threads";
    }
}

TEST(VoxelDeterminism, DenseAreaLevelsGiveTheBitsOfTheBrickPath) {
    // With a budget one byte short of the whole grid the dense area levels are not built and the
    // cones read coverage() instead: the same floats by construction, so the same AO bits.
    const Scene scene = make_builtin("wall?H=3&size=3");
    const VoxelGrid full = build_voxel_grid(scene, {0.1});
    const VoxelGrid lean = build_voxel_grid(scene, {0.1, full.bytes() - 1});
    ASSERT_NE(full.area_counts(1), nullptr);
    ASSERT_EQ(lean.area_counts(1), nullptr);
    EXPECT_LT(lean.bytes(), full.bytes());
    const testing::Synthetic sy = corner_view();
    Plane<float> a, b;
    for (int cones : {4, 16}) {
        cone_trace_ao_plane(full, sy.view, sy.gb.depth, sy.gb.normal, {1.0f, cones}, {0, 0, 96, 64}, a);
        cone_trace_ao_plane(lean, sy.view, sy.gb.depth, sy.gb.normal, {1.0f, cones}, {0, 0, 96, 64}, b);
        EXPECT_TRUE(testing::same_bits(a, b)) << cones << " cones";
        int occluded = 0;
        for (float v : a.data) occluded += v > 0.05f;
        EXPECT_GT(occluded, 200);  // the coarse levels were read
    }
}

// ---- Numbers at the edges ----------------------------------------------------------------------
TEST(VoxelEdges, SceneAMillionFromTheOriginIsTheSceneAtIt) {
    const dvec3 shift(1e6, -1e6, 1e6);
    const Scene near = make_builtin("wall?H=3&size=3");
    const VoxelGrid a = build_voxel_grid(near, {0.125}), b = build_voxel_grid(shifted(near, shift), {0.125});
    ASSERT_EQ(a.size(0), b.size(0));
    EXPECT_TRUE(grid_bits(a) == grid_bits(b));
    for (double h : {0.2, 0.5, 0.8}) {
        const float oa = cone_trace_ao(a, grid_point(a, {0.0, 0.0, h}), {0, 1, 0}, {1.0f, 16});
        const float ob = cone_trace_ao(b, grid_point(b, shift + dvec3(0.0, 0.0, h)), {0, 1, 0}, {1.0f, 16});
        EXPECT_GT(oa, 0.01f);
        EXPECT_NEAR(ob, oa, 1e-6f) << h;
    }
    // The plane form from a camera out there, against the same camera at the origin.
    const testing::Synthetic sa = corner_view(), sb = corner_view(shift);
    Plane<float> pa, pb;
    cone_trace_ao_plane(a, sa.view, sa.gb.depth, sa.gb.normal, {1.0f, 16}, {0, 0, 96, 64}, pa);
    cone_trace_ao_plane(b, sb.view, sb.gb.depth, sb.gb.normal, {1.0f, 16}, {0, 0, 96, 64}, pb);
    double diff = 0.0;
    for (size_t i = 0; i < pa.data.size(); ++i) diff += std::abs(pa.data[i] - pb.data[i]);
    EXPECT_LT(diff / double(pa.data.size()), 1e-3);
}

TEST(VoxelEdges, MillimetreScenesAreScaleInvariant) {
    // The corner at 7 mm: the same grid in voxel units and the same O at the scaled points.
    const double k = 0.007;
    const VoxelGrid a = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.125});
    const VoxelGrid b = build_voxel_grid(make_builtin("wall?H=0.021&size=0.021"), {0.125 * k});
    EXPECT_TRUE(grid_bits(a) == grid_bits(b));
    for (double h : {0.2, 0.5, 0.8})
        EXPECT_NEAR(cone_trace_ao(b, grid_point(b, {0.0, 0.0, h * k}), {0, 1, 0}, {float(k), 16}),
                    cone_trace_ao(a, grid_point(a, {0.0, 0.0, h}), {0, 1, 0}, {1.0f, 16}), 1e-5f);
}

TEST(VoxelEdges, SharedMillimetreSpheresGiveFiniteAo) {
    const std::filesystem::path file = std::filesystem::path(testing::shared_dir()) / "scenes/khronos-tests/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf";
    OBSCURA_REQUIRE_SHARED_PATH(file);
    const Scene scene = load_scene(file.string());
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    const double radius = 0.05 * glm::length(hi - lo);
    ASSERT_LT(glm::length(hi - lo), 0.1);  // the scene is millimetres to centimetres across
    const VoxelGrid g = build_voxel_grid(scene, {default_voxel_size(radius)});
    EXPECT_GT(g.brick_count(), 0u);
    int occluded = 0;
    for (size_t t = 0; t < scene.triangle_count(); t += 7) {
        const dvec3 p0 = scene.positions[scene.indices[3 * t]], p1 = scene.positions[scene.indices[3 * t + 1]],
                    p2 = scene.positions[scene.indices[3 * t + 2]];
        const float o = cone_trace_ao(g, grid_point(g, (p0 + p1 + p2) / 3.0), vec3(glm::cross(p1 - p0, p2 - p0)), {float(radius), 8});
        ASSERT_TRUE(std::isfinite(o) && o >= 0.0f && o <= 1.0f) << o;
        occluded += o > 0.0f;
    }
    EXPECT_GT(occluded, 0);
}

TEST(VoxelEdges, SingleTriangleIsExactlyItsVoxels) {
    // The right triangle (0,0)-(a,0)-(0,b) at height zc: a voxel touches it iff it is in zc's
    // layer, its square touches the legs' quadrant box [0,a] x [0,b], and its lower-left corner
    // (the square's point nearest the origin's side of the hypotenuse) has x/a + y/b <= 1.
    const double a = 1.37, b = 0.83, zc = 0.2;
    const VoxelGrid g = build_voxel_grid(triangles_scene({{0, 0, zc}, {a, 0, zc}, {0, b, zc}}), {0.05});
    long long count;
    expect_occupancy(g, [&](int x, int y, int z) {
        if (!(voxel_lo(g, 2, z) <= zc && voxel_hi(g, 2, z) >= zc)) return false;
        const double x0 = voxel_lo(g, 0, x), y0 = voxel_lo(g, 1, y);
        if (voxel_hi(g, 0, x) < 0 || voxel_hi(g, 1, y) < 0 || x0 > a || y0 > b) return false;
        return x0 / a + y0 / b <= 1.0;
    }, count);
    EXPECT_GT(count, 100);
    EXPECT_GT(cone_trace_ao(g, grid_point(g, {0.3, 0.2, zc - 0.3}), {0, 0, 1}, {1.0f, 16}), 0.0f);  // under it, facing it
}

TEST(VoxelEdges, DegenerateTrianglesMarkTheVoxelsTheirSegmentOrPointTouches) {
    // Documented choice (docs/ao.md): a zero-area triangle is its segment or point, which marks
    // the voxels it touches; none of it is a crash or a non-finite value.
    const double y = 0.33, z = 0.71, x0 = 0.12, x1 = 1.49;
    const dvec3 p(0.5, 0.52, 0.9);
    Scene s = triangles_scene({{x0, y, z}, {0.8, y, z}, {x1, y, z}, p, p, p});
    const VoxelGrid g = build_voxel_grid(s, {0.1});
    long long count;
    expect_occupancy(g, [&](int ix, int iy, int iz) {
        auto in = [&](int axis, int i, double v) { return voxel_lo(g, axis, i) <= v && voxel_hi(g, axis, i) >= v; };
        const bool segment = in(1, iy, y) && in(2, iz, z) && voxel_lo(g, 0, ix) <= x1 && voxel_hi(g, 0, ix) >= x0;
        return segment || (in(0, ix, p.x) && in(1, iy, p.y) && in(2, iz, p.z));
    }, count);
    EXPECT_EQ(count, 15 + 1);  // the segment spans voxels 1..15 of its row (x from 1.5 to 15.2 voxels), the point one
    const float o = cone_trace_ao(g, grid_point(g, {0.5, 0.1, z}), {0, 1, 0}, {1.0f, 16});
    EXPECT_TRUE(std::isfinite(o) && o >= 0.0f && o <= 1.0f);
}

TEST(VoxelEdges, PastTheBudgetIsAClearError) {
    auto message = [](const Scene& scene, VoxelGridSettings settings) {
        try {
            build_voxel_grid(scene, settings);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    const Scene plane = make_builtin("plane?size=5");
    // The index and dense levels alone, then the bricks, then the grid's size limit.
    std::string m = message(plane, {0.01, 1000});
    EXPECT_NE(m.find("voxel size 0.01"), std::string::npos) << m;
    EXPECT_NE(m.find("budget of 1000 bytes"), std::string::npos) << m;
    m = message(plane, {0.01, size_t(1) << 20});
    EXPECT_NE(m.find("bytes of bricks"), std::string::npos) << m;
    EXPECT_NE(m.find("budget of 1048576 bytes"), std::string::npos) << m;
    m = message(make_builtin("plane?size=1000000"), {0.001});
    EXPECT_NE(m.find("voxel size 0.001"), std::string::npos) << m;
    for (double bad : {0.0, -1.0, double(NAN), double(INFINITY)}) EXPECT_NE(message(plane, {bad}).find("voxel size must be positive"), std::string::npos);
    // A budget that fits: the grid says what it holds.
    const VoxelGrid g = build_voxel_grid(plane, {0.01, size_t(64) << 20});
    EXPECT_GT(g.bytes(), g.brick_count() * sizeof(VoxelGrid::Brick));
    EXPECT_LE(g.bytes(), size_t(64) << 20);
}

TEST(VoxelEdges, NonFiniteInputsGiveZeroAndBadSettingsAreRefused) {
    const VoxelGrid g = build_voxel_grid(make_builtin("wall?H=3&size=3"), {0.125});
    const vec3 p = grid_point(g, {0.0, 0.0, 0.3});
    EXPECT_EQ(cone_trace_ao(g, vec3(NAN, 0, 0), {0, 1, 0}, {}), 0.0f);
    EXPECT_EQ(cone_trace_ao(g, p, vec3(0.0f), {}), 0.0f);
    EXPECT_EQ(cone_trace_ao(g, p, vec3(0, INFINITY, 0), {}), 0.0f);
    EXPECT_THROW(cone_trace_ao(g, p, {0, 1, 0}, {1.0f, 0}), UsageError);
    EXPECT_THROW(cone_trace_ao(g, p, {0, 1, 0}, {NAN, 16}), UsageError);
    EXPECT_THROW(cone_trace_ao(g, p, {0, 1, 0}, {1.0f, 16, 2.0f}), UsageError);
    testing::Synthetic sy = corner_view();
    sy.gb.depth.at(3, 3) = NAN;
    sy.gb.normal[0].at(5, 60) = INFINITY;
    Plane<float> ao;
    cone_trace_ao_plane(g, sy.view, sy.gb.depth, sy.gb.normal, {1.0f, 8}, {0, 0, 96, 64}, ao);
    for (float v : ao.data) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f);
    EXPECT_EQ(ao.at(3, 3), 0.0f);
}

// The measurements behind default_voxel_size and the start offset (docs/ao.md), printed:
//   build/bin/test_voxel --gtest_also_run_disabled_tests --gtest_filter='*Measure*'
// Corner: RMSE and bias against the closed form over floor points h = 0.05 .. 1.0 d from the wall.
// Sphere: a lone convex sphere has O = 0 everywhere outside; the mean O over its surface is the
// self-occlusion the offset has to remove.
TEST(VoxelMeasure, DISABLED_CornerAndSelfOcclusionAgainstVoxelSizeAndOffset) {
    const Scene wall = make_builtin("wall?H=3&size=3");
    const Scene sphere = spheres_without_floor("spheres?n=1&seg=48");
    dvec3 lo, hi;
    sphere.bounds(lo, hi);
    const dvec3 centre = 0.5 * (lo + hi);
    const double r = 0.5 * (hi.x - lo.x);
    std::printf("voxels/d  cones  offset  corner_rmse  corner_bias  sphere_mean_O  (d = 1, sphere radius %.2f)\n", r);
    for (double per : {4.0, 8.0, 16.0}) {
        const double d = 1.0, s = d / per;
        const VoxelGrid g = build_voxel_grid(wall, {s});
        const VoxelGrid gs = build_voxel_grid(sphere, {s});
        for (int k : {4, 8, 16, 64})
            for (float offset : {0.0f, 0.5f, 1.0f, 2.0f}) {
                const ConeSettings cs{float(d), k, 0.0f, offset};
                double se = 0.0, bias = 0.0;
                int n = 0;
                for (double h = 0.05; h <= 1.0001; h += 0.05, ++n) {
                    const double e = cone_trace_ao(g, grid_point(g, {0.1, 0.0, h}), {0, 1, 0}, cs) - wall_occlusion(h, d);
                    se += e * e;
                    bias += e;
                }
                double sphere_o = 0.0;
                int m = 0;
                for (int i = 0; i < 200; ++i, ++m) {
                    // Fibonacci points on the upper 3/4 of the sphere (the lower pole sits on no floor here).
                    const double zc = 1.0 - 1.5 * (i + 0.5) / 200.0, rho = std::sqrt(1.0 - zc * zc), phi = i * 2.39996322972865332;
                    const dvec3 dir(rho * std::cos(phi), zc, rho * std::sin(phi));
                    sphere_o += cone_trace_ao(gs, grid_point(gs, centre + r * dir), vec3(dir), cs);
                }
                std::printf("%9.0f  %5d  %6.1f  %11.4f  %11.4f  %13.4f\n", per, k, offset, std::sqrt(se / n), bias / n, sphere_o / m);
            }
    }
}
}  // namespace
}  // namespace obscura
