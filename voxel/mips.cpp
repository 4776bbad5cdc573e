// The coverage pyramid (voxel.h): level m's voxel is the mean of its 8 children's coverage, a
// child outside the grid counting as empty. Levels 1 to 3 are computed inside each brick from
// its bits as counts (level 3: the whole brick's), and levels 4 and up are dense floats over the
// grid (a missing brick is an empty child). Every value is k / 8^m for an integer k, so up to
// level 8 (8^8 = 2^24) the float sums of 8 children are exact and their order cannot change a
// bit; past it the loops' fixed order keeps the bits.
#include <algorithm>
#include <bit>

#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr int kB = VoxelGrid::kBrick;

// Level 1 from the bits: the occupied voxels of each 2x2x2 block.
void brick_level1(VoxelGrid::Brick& b) {
    for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x) {
                // The 2x2 square at (2x, 2y) of a z word: bits 2x + 8 (2y) and their neighbours.
                const uint64_t square = uint64_t(0x303) << (2 * x + kB * 2 * y);
                const int count = std::popcount(b.bits[2 * z] & square) + std::popcount(b.bits[2 * z + 1] & square);
                b.count1[x + 4 * (y + 4 * z)] = uint8_t(count);
            }
}

void brick_levels2and3(VoxelGrid::Brick& b) {
    int total = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) {
                int sum = 0;
                for (int c = 0; c < 8; ++c) sum += b.count1[(2 * x + (c & 1)) + 4 * ((2 * y + (c >> 1 & 1)) + 4 * (2 * z + (c >> 2)))];
                b.count2[x + 2 * (y + 2 * z)] = uint8_t(sum);
                total += sum;
            }
    b.count3 = uint16_t(total);
}
}  // namespace

void VoxelGrid::build_mips() {
    const int chunk = 1024;
    parallel_for_each_index(int((bricks_.size() + chunk - 1) / chunk), [&](int c) {
        const size_t end = std::min(bricks_.size(), size_t(c + 1) * chunk);
        for (size_t i = size_t(c) * chunk; i < end; ++i) {
            brick_level1(bricks_[i]);
            brick_levels2and3(bricks_[i]);
        }
    });
    coarse_.clear();
    for (int level = 4; level_size(level - 1, 0) * level_size(level - 1, 1) * level_size(level - 1, 2) > 1; ++level) {
        const int px = level_size(level - 1, 0), py = level_size(level - 1, 1), pz = level_size(level - 1, 2);
        const int nx = level_size(level, 0), ny = level_size(level, 1), nz = level_size(level, 2);
        std::vector<float> next(size_t(nx) * size_t(ny) * size_t(nz));
        const std::vector<float>* prev = coarse_.empty() ? nullptr : &coarse_.back();
        // Level 3 is the bricks' own mean (0 where there is none), coarser levels the dense ones.
        auto child = [&](int cx, int cy, int cz) {
            if (cx >= px || cy >= py || cz >= pz) return 0.0f;  // past an odd-sized level's edge: empty
            if (!prev) {
                const uint32_t b = brick_at(cx, cy, cz);
                return b == kNoBrick ? 0.0f : float(bricks_[b].count3) / 512.0f;
            }
            return (*prev)[size_t(cx) + size_t(px) * (size_t(cy) + size_t(py) * size_t(cz))];
        };
        parallel_for_each_index(nz, [&](int z) {
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) {
                    float sum = 0.0f;
                    for (int dz = 0; dz < 2; ++dz)
                        for (int dy = 0; dy < 2; ++dy)
                            for (int dx = 0; dx < 2; ++dx) sum += child(2 * x + dx, 2 * y + dy, 2 * z + dz);
                    next[size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * size_t(z))] = sum / 8.0f;
                }
        });
        coarse_.push_back(std::move(next));
    }
}
void VoxelGrid::build_area_counts() {
    for (int level = 1; level <= 3; ++level) {
        const int nx = level_size(level, 0), ny = level_size(level, 1), nz = level_size(level, 2);
        const size_t px = size_t(nx) + 2, py = size_t(ny) + 2;
        std::vector<uint8_t>& out = area_[level - 1];
        out.assign(px * py * (size_t(nz) + 2), 0);
        const float per_voxel = float(1 << (3 * level));  // coverage x 8^m is the count, exactly
        const int cap = 1 << (2 * level);
        parallel_for_each_index(nz, [&](int z) {  // one z plane per task
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) {
                    const int count = int(coverage(level, x, y, z) * per_voxel);
                    out[size_t(x + 1) + px * (size_t(y + 1) + py * size_t(z + 1))] = uint8_t(std::min(count, cap));
                }
        });
    }
}
}  // namespace obscura
