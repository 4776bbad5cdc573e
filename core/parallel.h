#pragma once
// Parallel loops over screen tiles. Every tile is owned by exactly one task and the partition
// does not depend on the thread count (grain 1, simple partitioner), so work inside a tile runs
// in submission order and results are bit-identical for 1, 2 or N threads.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace obscura {
constexpr int kTileSize = 64;  // pixels; 64x64 tiles as in llvmpipe and Larrabee

struct TileRect { int x0, y0, x1, y1; };  // half-open pixel rectangle

struct TileGrid {
    int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
    TileGrid() = default;
    TileGrid(int w, int h)
        : width(w), height(h), tiles_x((w + kTileSize - 1) / kTileSize), tiles_y((h + kTileSize - 1) / kTileSize) {}
    int count() const { return tiles_x * tiles_y; }
    TileRect rect(int tile) const {
        int tx = tile % tiles_x, ty = tile / tiles_x;
        int x0 = tx * kTileSize, y0 = ty * kTileSize;
        return {x0, y0, x0 + kTileSize < width ? x0 + kTileSize : width, y0 + kTileSize < height ? y0 + kTileSize : height};
    }
};

// fn(int index) for index in [0, count), each index on one task.
template <class Fn>
void parallel_for_each_index(int count, Fn&& fn) {
    tbb::parallel_for(tbb::blocked_range<int>(0, count, 1),
                      [&](const tbb::blocked_range<int>& r) {
                          for (int i = r.begin(); i != r.end(); ++i) fn(i);
                      },
                      tbb::simple_partitioner());
}

// fn(const TileRect&, int tile) for every tile of the grid.
template <class Fn>
void parallel_for_tiles(const TileGrid& grid, Fn&& fn) {
    parallel_for_each_index(grid.count(), [&](int t) { fn(grid.rect(t), t); });
}
}  // namespace obscura
