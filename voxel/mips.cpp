// The coverage pyramid (voxel.h): level m's voxel is the mean of its 8 children's coverage, a
// child outside the grid counting as empty. Levels 1 and 2 are computed inside each brick from
// its bits, level 3 is each brick's mean (0 where there is no brick), and levels 4 and up are
// dense. Every value is k / 8^m for an integer k and sums of 8 such values are exact in float,
// so the order of the additions cannot change a bit; the loops keep a fixed order anyway.
#include <bit>

#include "voxel/voxel.h"

namespace obscura {
namespace {
constexpr int kB = VoxelGrid::kBrick;

// Level 1 from the bits: the occupied voxels of each 2x2x2 block, over 8.
void brick_level1(VoxelGrid::Brick& b) {
    for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x) {
                // The 2x2 square at (2x, 2y) of a z word: bits 2x + 8 (2y) and their neighbours.
                const uint64_t square = uint64_t(0x303) << (2 * x + kB * 2 * y);
                const int count = std::popcount(b.bits[2 * z] & square) + std::popcount(b.bits[2 * z + 1] & square);
                b.mip1[x + 4 * (y + 4 * z)] = float(count) / 8.0f;
            }
}

// Mean of the 8 children of (x, y, z) in a level of n^3 voxels stored x + n (y + n z).
float mean_of_children(const float* child, int n, int x, int y, int z) {
    float sum = 0.0f;
    for (int dz = 0; dz < 2; ++dz)
        for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) sum += child[(2 * x + dx) + n * ((2 * y + dy) + n * (2 * z + dz))];
    return sum / 8.0f;
}

void brick_level2(VoxelGrid::Brick& b) {
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 2; ++y)
            for (int x = 0; x < 2; ++x) b.mip2[x + 2 * (y + 2 * z)] = mean_of_children(b.mip1, 4, x, y, z);
}
}  // namespace

void VoxelGrid::build_mips() {
    const int chunk = 1024;
    parallel_for_each_index(int((bricks_.size() + chunk - 1) / chunk), [&](int c) {
        const size_t end = std::min(bricks_.size(), size_t(c + 1) * chunk);
        for (size_t i = size_t(c) * chunk; i < end; ++i) {
            brick_level1(bricks_[i]);
            brick_level2(bricks_[i]);
        }
    });
    coarse_.clear();
    coarse_.emplace_back(brick_of_cell_.size());
    std::vector<float>& level3 = coarse_.back();
    parallel_for_each_index(cells_[2], [&](int z) {
        const size_t layer = size_t(cells_[0]) * size_t(cells_[1]);
        for (size_t i = size_t(z) * layer; i < size_t(z + 1) * layer; ++i) {
            const uint32_t b = brick_of_cell_[i];
            level3[i] = b == kNoBrick ? 0.0f : mean_of_children(bricks_[b].mip2, 2, 0, 0, 0);
        }
    });
    for (int level = 4;; ++level) {
        const int px = level_size(level - 1, 0), py = level_size(level - 1, 1), pz = level_size(level - 1, 2);
        if (px == 1 && py == 1 && pz == 1) break;
        const int nx = level_size(level, 0), ny = level_size(level, 1), nz = level_size(level, 2);
        std::vector<float> next(size_t(nx) * size_t(ny) * size_t(nz));
        const std::vector<float>& prev = coarse_.back();
        parallel_for_each_index(nz, [&](int z) {
            for (int y = 0; y < ny; ++y)
                for (int x = 0; x < nx; ++x) {
                    // Children past the previous level's edge (an odd size) are empty.
                    float sum = 0.0f;
                    for (int dz = 0; dz < 2; ++dz)
                        for (int dy = 0; dy < 2; ++dy)
                            for (int dx = 0; dx < 2; ++dx) {
                                const int cx = 2 * x + dx, cy = 2 * y + dy, cz = 2 * z + dz;
                                if (cx < px && cy < py && cz < pz) sum += prev[size_t(cx) + size_t(px) * (size_t(cy) + size_t(py) * size_t(cz))];
                            }
                    next[size_t(x) + size_t(nx) * (size_t(y) + size_t(ny) * size_t(z))] = sum / 8.0f;
                }
        });
        coarse_.push_back(std::move(next));
    }
}
}  // namespace obscura
