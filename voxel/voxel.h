#pragma once
// Voxel-accelerated ambient occlusion: a conservative occupancy grid of a Scene's
// triangles with a mip pyramid of coverage fractions, built once per scene and geometry, and
// cones traced through it (Crassin, Neyret, Sainz, Green & Eisemann 2011, "Interactive Indirect
// Illumination Using Voxel Cone Tracing") to estimate the reference's
//   O(p, n) = 1/pi * Integral_Omega V_d(p, w) (n . w) dw.
// The method, its weights, start offset, default size and memory: docs/ao.md, "Voxel cone tracing".
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "core/parallel.h"
#include "core/plane.h"
#include "rasterizer/view.h"
#include "scene/scene.h"

namespace obscura {
// The voxel size the AO radius asks for when the caller gives none: radius / 8 (measured on the
// floor-and-wall corner, docs/ao.md).
double default_voxel_size(double ao_radius);

struct VoxelGridSettings {
    double voxel_size = 0.0;                  // world units, > 0 and finite
    size_t budget_bytes = size_t(512) << 20;  // refused (Error) past this
};

// The grid covers the scene's bounds with 1.5 voxels of margin on every side. Level 0 is
// occupancy (1 where a voxel, as a closed box, touches a triangle: Akenine-Moller 2001), stored in
// bricks of 8^3 voxels that exist only where something is; level m's voxel is the mean of its 8
// children's coverage (level m spans 2^m level-0 voxels a side). Levels 1 to 3 live in the
// bricks, levels 4 and up are dense. Memory: 4 bytes of index per brick cell (512 voxels), 144
// per brick, the dense levels (4/7 byte per brick cell), and, when the budget leaves room, levels
// 1 to 3 again as dense byte counts for the cones (73 bytes per brick cell). Positions are
// relative to origin().
class VoxelGrid {
  public:
    static constexpr int kBrick = 8;  // level-0 voxels per brick side
    // One brick's levels 0 to 3 as counts of occupied level-0 voxels (coverage at level m is the
    // count over 8^m, exactly: the mean of the children's): 64 + 64 + 8 + 2 bytes, 144 with padding.
    struct Brick {
        uint64_t bits[8];     // level 0: word z, bit x + 8 y
        uint8_t count1[64];   // level 1: 4^3, index x + 4 (y + 4 z), 0..8
        uint8_t count2[8];    // level 2: 2^3, 0..64
        uint16_t count3;      // level 3: the whole brick, 0..512
    };

    dvec3 origin() const { return origin_; }   // world position of voxel (0, 0, 0)'s low corner
    double voxel_size() const { return voxel_size_; }
    int size(int axis) const { return dims_[axis]; }  // level-0 voxels per axis (a multiple of 8)
    int levels() const { return int(coarse_.size()) + 4; }  // 0 .. levels() - 1
    size_t brick_count() const { return bricks_.size(); }
    size_t bytes() const;  // what the grid holds in memory
    int level_size(int level, int axis) const { return level_dims_[level][axis]; }  // voxels per axis at a level

    // Level-0 occupancy and level-m coverage in [0, 1] of voxel (x, y, z) of that level; 0 outside.
    bool occupied(int x, int y, int z) const;
    float coverage(int level, int x, int y, int z) const;
    // Levels 1 to 3 as area counts min(count, 4^m) (the cones read coverage x 2^m = count / 4^m,
    // at most 1: docs/ao.md), dense with one voxel of zero padding on every side: voxel (x, y, z)
    // of level m at (x + 1) + (nx + 2) ((y + 1) + (ny + 2) (z + 1)), x, y, z from -1 to n. Built
    // when they fit the budget after the bricks (about 0.14 byte per level-0 voxel), else null:
    // the same values come from coverage() then, slower.
    const uint8_t* area_counts(int level) const {
        return level >= 1 && level <= 3 && !area_[level - 1].empty() ? area_[level - 1].data() : nullptr;
    }
    // A world point relative to origin(), from one relative to `from` (computed in double).
    vec3 relative(vec3 p, dvec3 from) const { return vec3(dvec3(p) + (from - origin_)); }

  private:
    friend VoxelGrid build_voxel_grid(const Scene&, const VoxelGridSettings&);
    static constexpr uint32_t kNoBrick = 0xffffffffu;
    dvec3 origin_{0.0};
    double voxel_size_ = 1.0;
    int dims_[3] = {0, 0, 0};    // level-0 voxels
    int cells_[3] = {0, 0, 0};  // brick cells
    std::vector<uint32_t> brick_of_cell_;     // x + bx (y + by z), kNoBrick where empty
    std::vector<Brick> bricks_;
    std::vector<std::vector<float>> coarse_;  // levels 4, 5, ...: dense, x + nx (y + ny z)
    std::vector<uint8_t> area_[3];            // levels 1 to 3: area_counts()
    static constexpr int kMaxLevels = 32;      // 2^28 voxels a side at most: 29 levels
    int level_dims_[kMaxLevels][3] = {};       // voxels per axis at each level
    uint32_t brick_at(int bx, int by, int bz) const {
        return brick_of_cell_[size_t(bx) + size_t(cells_[0]) * (size_t(by) + size_t(cells_[1]) * size_t(bz))];
    }
    void build_mips();
    void build_area_counts();
};

// Inline: a cone sample is a few of these, and a call each was a fifth of the march's time.
inline bool VoxelGrid::occupied(int x, int y, int z) const {
    if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] || z >= dims_[2]) return false;
    const uint32_t b = brick_at(x >> 3, y >> 3, z >> 3);  // kBrick = 8
    return b != kNoBrick && (bricks_[b].bits[z & 7] >> ((x & 7) + 8 * (y & 7)) & 1u);
}

inline float VoxelGrid::coverage(int level, int x, int y, int z) const {
    if (level < 0 || level >= levels() || x < 0 || y < 0 || z < 0 || x >= level_size(level, 0) ||
        y >= level_size(level, 1) || z >= level_size(level, 2))
        return 0.0f;
    if (level == 0) return occupied(x, y, z) ? 1.0f : 0.0f;
    if (level <= 3) {
        // This level's voxels per brick side are 2^(3 - level): shifts and masks, not divisions
        // (x, y, z >= 0 here), which were most of a cone sample's cost.
        const int shift = 3 - level, mask = (1 << shift) - 1;
        const uint32_t b = brick_at(x >> shift, y >> shift, z >> shift);
        if (b == kNoBrick) return 0.0f;
        const int i = (x & mask) + ((y & mask) << shift) + ((z & mask) << (2 * shift));
        const int count = level == 1 ? bricks_[b].count1[i] : level == 2 ? bricks_[b].count2[i] : bricks_[b].count3;
        return float(count) / float(1 << (3 * level));
    }
    const int nx = level_size(level, 0), ny = level_size(level, 1);
    return coarse_[size_t(level - 4)][size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * size_t(z))];
}

// Throws Error for a voxel size that is not positive and finite, or a grid past the budget (naming
// the voxel size, the grid's size and the budget). An empty scene gives an empty grid (no bricks).
// Parallel over slabs of one brick layer (z), each owned by one task: the same bits for any
// thread count.
VoxelGrid build_voxel_grid(const Scene& scene, const VoxelGridSettings& settings);

struct ConeSettings {
    float radius = 0.5f;        // d, world units: the AO radius and the cones' range
    int cones = 16;             // K
    float half_angle = 0.0f;    // radians; 0: acos(1 - 1/K), each cone 1/K of the hemisphere's solid angle
    float start_offset = 1.0f;  // the cones' apex, in voxels along the normal
};

// O at a point and unit normal, both relative to grid.origin() (VoxelGrid::relative). K cones at a
// cosine-weighted stratified set of directions with equal weights 1/K; coverage accumulated front
// to back. In [0, 1]; 0 for a non-finite point or normal.
float cone_trace_ao(const VoxelGrid& grid, vec3 point, vec3 normal, const ConeSettings& settings);

// O for every pixel of `window` (pixel rectangle of the input planes) from a depth plane (view
// depth, View::unproject; >= view.zfar is background, O = 0) and world-space unit normals, as the
// G-buffer's Z and N hold them. `ao` gets the planes' size if it has another and only the window's
// pixels are written. Tiles of 64x64 in parallel; deterministic per pixel.
void cone_trace_ao_plane(const VoxelGrid& grid, const View& view, const Plane<float>& depth,
                         const Plane<float> (&normal)[3], const ConeSettings& settings, const TileRect& window,
                         Plane<float>& ao);
}  // namespace obscura
