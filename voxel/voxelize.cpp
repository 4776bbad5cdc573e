// Conservative voxelisation of a Scene's triangles (voxel.h): a voxel, as a closed box, is occupied
// when it touches a triangle. Per triangle, candidates are found by a column walk along the
// normal's dominant axis and decided by the separating-axis test of Akenine-Moller 2001. The grid
// is cut into slabs one brick layer thick (z); each slab is owned by one task, which walks its
// triangles in index order and allocates its bricks in the order it meets them; the slabs' bricks
// are then concatenated in slab order, so the layout, like the bits, is the same for any thread count.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <string>

#include "core/error.h"
#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr int kB = VoxelGrid::kBrick;
constexpr int kTriangleChunk = 4096;  // triangles per task when their slab ranges are computed

// A triangle in voxel units relative to the grid's origin (double, so a scene far from the world
// origin keeps its precision: the subtraction happens before the scaling).
struct VoxelTriangle {
    dvec3 v[3];
};

VoxelTriangle voxel_triangle(const Scene& scene, size_t t, dvec3 origin, double inv_size) {
    VoxelTriangle tri;
    for (int k = 0; k < 3; ++k) tri.v[k] = (scene.positions[scene.indices[3 * t + size_t(k)]] - origin) * inv_size;
    return tri;
}

// The voxels [i, i + 1] that touch [lo, hi] (closed), clipped to [0, n - 1]; i0 > i1 when none.
void touching_range(double lo, double hi, int n, int& i0, int& i1) {
    i0 = std::max(0, int(std::ceil(lo)) - 1);
    i1 = std::min(n - 1, int(std::floor(hi)));
}

// One axis of the separating-axis test: the triangle's projections p0..p2 against the box's
// radius r. A zero axis (a degenerate triangle's) projects everything to 0 and separates nothing.
bool separates(double p0, double p1, double p2, double r) {
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
}

// Akenine-Moller 2001, "Fast 3D Triangle-Box Overlap Testing": the unit box centred at c and the
// triangle overlap unless one of 13 axes separates them: the box's 3 normals (the caller's
// candidate ranges are exactly the bounding-box overlap, so they are not tested again), the
// triangle's normal n, and the 9 cross products of the box's axes with the triangle's edges.
bool triangle_touches_voxel(const VoxelTriangle& tri, dvec3 n, dvec3 c) {
    const dvec3 a = tri.v[0] - c, b = tri.v[1] - c, d = tri.v[2] - c;
    const double h = 0.5;
    const double plane = glm::dot(n, a);
    if (std::abs(plane) > h * (std::abs(n.x) + std::abs(n.y) + std::abs(n.z))) return false;
    const dvec3 edges[3] = {b - a, d - b, a - d};
    for (const dvec3& f : edges) {
        // x cross f = (0, -f.z, f.y), y cross f = (f.z, 0, -f.x), z cross f = (-f.y, f.x, 0).
        const double rx = h * (std::abs(f.z) + std::abs(f.y)), ry = h * (std::abs(f.z) + std::abs(f.x)),
                     rz = h * (std::abs(f.y) + std::abs(f.x));
        if (separates(f.y * a.z - f.z * a.y, f.y * b.z - f.z * b.y, f.y * d.z - f.z * d.y, rx)) return false;
        if (separates(f.z * a.x - f.x * a.z, f.z * b.x - f.x * b.z, f.z * d.x - f.x * d.z, ry)) return false;
        if (separates(f.x * a.y - f.y * a.x, f.x * b.y - f.y * b.x, f.x * d.y - f.y * d.x, rz)) return false;
    }
    return true;
}

// The plane the column walk follows: the triangle's own (normal, offset), or for a triangle too
// thin for its normal to have a direction (a segment or a point, area ~ 0) a plane through its
// longest edge. `spread` bounds every triangle point's distance from the plane (in units of |n|),
// so the walk stays conservative whatever the rounding.
struct WalkPlane {
    dvec3 n;
    double offset, spread;
};

WalkPlane walk_plane(const VoxelTriangle& tri, dvec3 normal) {
    const dvec3 e[3] = {tri.v[1] - tri.v[0], tri.v[2] - tri.v[1], tri.v[0] - tri.v[2]};
    int longest = 0;
    for (int k = 1; k < 3; ++k)
        if (glm::dot(e[k], e[k]) > glm::dot(e[longest], e[longest])) longest = k;
    const double l2 = glm::dot(e[longest], e[longest]);
    WalkPlane p{normal, 0.0, 0.0};
    if (!(glm::length(normal) > 1e-9 * l2)) {
        const dvec3 f = glm::abs(e[longest]);
        const int least = f.x <= f.y && f.x <= f.z ? 0 : (f.y <= f.z ? 1 : 2);
        dvec3 axis(0.0);
        axis[least] = 1.0;
        p.n = l2 > 0.0 ? glm::cross(e[longest], axis) : dvec3(0, 0, 1);
    }
    p.offset = glm::dot(p.n, tri.v[0]);
    for (int k = 1; k < 3; ++k) p.spread = std::max(p.spread, std::abs(glm::dot(p.n, tri.v[k]) - p.offset));
    return p;
}

// One slab's voxelisation: its bricks, and its brick layer of the grid's index (slab-local indices).
struct SlabBricks {
    std::vector<VoxelGrid::Brick> bricks;
};
}  // namespace

double default_voxel_size(double ao_radius) { return ao_radius / 8.0; }

size_t VoxelGrid::bytes() const {
    size_t b = brick_of_cell_.size() * sizeof(uint32_t) + bricks_.size() * sizeof(Brick);
    for (const auto& level : coarse_) b += level.size() * sizeof(float);
    for (const auto& level : area_) b += level.size();
    return b;
}

VoxelGrid build_voxel_grid(const Scene& scene, const VoxelGridSettings& settings) {
    const double s = settings.voxel_size;
    if (!(s > 0.0) || !std::isfinite(s))
        throw Error("voxel grid: the voxel size must be positive and finite, not " + std::to_string(s));
    scene.validate();
    VoxelGrid g;
    g.voxel_size_ = s;
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    // A margin of 1.5 voxels: a surface on the bounds is inside the grid, and an axis-aligned one
    // there sits at a voxel's centre, one voxel thick, not on a face between two.
    g.origin_ = lo - dvec3(1.5 * s);
    for (int a = 0; a < 3; ++a) {
        const double voxels = std::ceil((hi[a] - lo[a]) / s + 3.0);
        if (voxels > double(1 << 28)) {
            std::ostringstream m;
            m << "voxel grid: voxel size " << s << " makes " << voxels << " voxels along axis " << a
              << ", past the grid's limit of 2^28 (budget " << settings.budget_bytes << " bytes); choose a larger voxel size";
            throw Error(m.str());
        }
        g.dims_[a] = (int(voxels) + kB - 1) / kB * kB;
        g.cells_[a] = g.dims_[a] / kB;
        // Levels 0 to 3 halve the multiple of 8 exactly; from the brick cells on, an odd size rounds up.
        for (int level = 0, n = g.dims_[a]; level < VoxelGrid::kMaxLevels; ++level, n = level <= 3 ? n / 2 : (n + 1) / 2)
            g.level_dims_[level][a] = n;
    }
    // What the grid needs before any brick: the brick index and the dense levels 4 and up.
    double fixed = double(g.cells_[0]) * g.cells_[1] * g.cells_[2] * sizeof(uint32_t);
    for (int level = 4; g.level_size(level - 1, 0) * g.level_size(level - 1, 1) * g.level_size(level - 1, 2) > 1; ++level)
        fixed += double(g.level_size(level, 0)) * g.level_size(level, 1) * g.level_size(level, 2) * sizeof(float);
    auto over_budget = [&](const std::string& what) {
        std::ostringstream m;
        m << "voxel grid: voxel size " << s << " over the scene's bounds makes a " << g.dims_[0] << " x " << g.dims_[1]
          << " x " << g.dims_[2] << " grid needing " << what << ", more than the budget of " << settings.budget_bytes
          << " bytes; choose a larger voxel size";
        return Error(m.str());
    };
    if (fixed > double(settings.budget_bytes)) throw over_budget(std::to_string(size_t(fixed)) + " bytes before any brick");
    g.brick_of_cell_.assign(size_t(g.cells_[0]) * size_t(g.cells_[1]) * size_t(g.cells_[2]), VoxelGrid::kNoBrick);

    // Each triangle's brick layers, then the triangles of each layer in index order.
    const size_t triangles = scene.triangle_count();
    const int slabs = g.cells_[2];
    const double inv = 1.0 / s;
    std::vector<int32_t> first_slab(triangles), last_slab(triangles);
    parallel_for_each_index(int((triangles + kTriangleChunk - 1) / kTriangleChunk), [&](int chunk) {
        const size_t end = std::min(triangles, size_t(chunk + 1) * kTriangleChunk);
        for (size_t t = size_t(chunk) * kTriangleChunk; t < end; ++t) {
            const VoxelTriangle tri = voxel_triangle(scene, t, g.origin_, inv);
            int z0, z1;
            touching_range(std::min({tri.v[0].z, tri.v[1].z, tri.v[2].z}), std::max({tri.v[0].z, tri.v[1].z, tri.v[2].z}),
                           g.dims_[2], z0, z1);
            first_slab[t] = z0 / kB;
            last_slab[t] = z1 / kB;
        }
    });
    std::vector<size_t> slab_start(size_t(slabs) + 1, 0);
    for (size_t t = 0; t < triangles; ++t)
        for (int z = first_slab[t]; z <= last_slab[t]; ++z) ++slab_start[size_t(z) + 1];
    for (int z = 0; z < slabs; ++z) slab_start[size_t(z) + 1] += slab_start[size_t(z)];
    std::vector<uint32_t> slab_triangles(slab_start.back());
    {
        std::vector<size_t> fill(slab_start.begin(), slab_start.end() - 1);
        for (size_t t = 0; t < triangles; ++t)
            for (int z = first_slab[t]; z <= last_slab[t]; ++z) slab_triangles[fill[size_t(z)]++] = uint32_t(t);
    }

    // The slabs, each owned by one task. The budget is shared through an integer counter of
    // bricks; whether it is exceeded does not depend on the order the slabs run in.
    const double budget_bricks = (double(settings.budget_bytes) - fixed) / double(sizeof(VoxelGrid::Brick));
    std::atomic<size_t> bricks_made{0};
    std::atomic<bool> over{false};
    std::vector<SlabBricks> slab_bricks(static_cast<size_t>(slabs));
    parallel_for_each_index(slabs, [&](int slab) {
        std::vector<VoxelGrid::Brick>& bricks = slab_bricks[size_t(slab)].bricks;
        uint32_t* layer = g.brick_of_cell_.data() + size_t(slab) * size_t(g.cells_[0]) * size_t(g.cells_[1]);
        auto set = [&](int x, int y, int z) {
            uint32_t& b = layer[size_t(x / kB) + size_t(g.cells_[0]) * size_t(y / kB)];
            if (b == VoxelGrid::kNoBrick) {
                if (double(bricks_made.fetch_add(1) + 1) > budget_bricks) over = true;
                b = uint32_t(bricks.size());
                bricks.push_back({});
            }
            bricks[b].bits[z % kB] |= uint64_t(1) << ((x % kB) + kB * (y % kB));
        };
        const int slab_z0 = slab * kB, slab_z1 = slab_z0 + kB - 1;
        for (size_t i = slab_start[size_t(slab)]; i < slab_start[size_t(slab) + 1] && !over; ++i) {
            const VoxelTriangle tri = voxel_triangle(scene, slab_triangles[i], g.origin_, inv);
            const dvec3 n = glm::cross(tri.v[1] - tri.v[0], tri.v[2] - tri.v[0]);
            const WalkPlane plane = walk_plane(tri, n);
            int r0[3], r1[3];
            for (int a = 0; a < 3; ++a)
                touching_range(std::min({tri.v[0][a], tri.v[1][a], tri.v[2][a]}), std::max({tri.v[0][a], tri.v[1][a], tri.v[2][a]}),
                               g.dims_[a], r0[a], r1[a]);
            r0[2] = std::max(r0[2], slab_z0);
            r1[2] = std::min(r1[2], slab_z1);
            // Columns along the walk plane's dominant axis w: in each, the voxels the plane's slab
            // |n . x - offset| <= spread reaches over the column's square.
            const dvec3 an = glm::abs(plane.n);
            const int w = an.x >= an.y && an.x >= an.z ? 0 : (an.y >= an.z ? 1 : 2), u = (w + 1) % 3, v = (w + 2) % 3;
            const double inv_nw = 1.0 / plane.n[w];
            const double slack = plane.spread * std::abs(inv_nw) + 1e-9 * (1.0 + std::abs(plane.offset * inv_nw));
            for (int iu = r0[u]; iu <= r1[u]; ++iu)
                for (int iv = r0[v]; iv <= r1[v]; ++iv) {
                    double wlo = 1e300, whi = -1e300;
                    for (int corner = 0; corner < 4; ++corner) {
                        const double cu = iu + (corner & 1), cv = iv + (corner >> 1);
                        const double wc = (plane.offset - plane.n[u] * cu - plane.n[v] * cv) * inv_nw;
                        wlo = std::min(wlo, wc);
                        whi = std::max(whi, wc);
                    }
                    int w0, w1;
                    touching_range(wlo - slack, whi + slack, g.dims_[w], w0, w1);
                    w0 = std::max(w0, r0[w]);
                    w1 = std::min(w1, r1[w]);
                    for (int iw = w0; iw <= w1; ++iw) {
                        int c[3];
                        c[u] = iu;
                        c[v] = iv;
                        c[w] = iw;
                        if (triangle_touches_voxel(tri, n, dvec3(c[0] + 0.5, c[1] + 0.5, c[2] + 0.5))) set(c[0], c[1], c[2]);
                    }
                }
        }
    });
    if (over) throw over_budget("more than " + std::to_string(settings.budget_bytes) + " bytes of bricks");

    // Concatenate the slabs' bricks in slab order and make their indices global.
    std::vector<size_t> base(size_t(slabs) + 1, 0);
    for (int z = 0; z < slabs; ++z) base[size_t(z) + 1] = base[size_t(z)] + slab_bricks[size_t(z)].bricks.size();
    g.bricks_.resize(base.back());
    parallel_for_each_index(slabs, [&](int slab) {
        const auto& local = slab_bricks[size_t(slab)].bricks;
        std::copy(local.begin(), local.end(), g.bricks_.begin() + std::ptrdiff_t(base[size_t(slab)]));
        uint32_t* layer = g.brick_of_cell_.data() + size_t(slab) * size_t(g.cells_[0]) * size_t(g.cells_[1]);
        for (size_t c = 0; c < size_t(g.cells_[0]) * size_t(g.cells_[1]); ++c)
            if (layer[c] != VoxelGrid::kNoBrick) layer[c] += uint32_t(base[size_t(slab)]);
    });
    g.build_mips();
    // The cones' dense area levels, only when they fit what the budget leaves.
    double area = 0.0;
    for (int level = 1; level <= 3; ++level)
        area += double(g.level_size(level, 0) + 2) * (g.level_size(level, 1) + 2) * (g.level_size(level, 2) + 2);
    if (double(g.bytes()) + area <= double(settings.budget_bytes)) g.build_area_counts();
    return g;
}
}  // namespace obscura
