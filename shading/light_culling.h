#pragma once
// Light culling: per screen tile (tiled, Lauritzen 2010) or per screen tile and depth slice
// (clustered, Olsson, Billeter and Assarsson 2012), the lights whose range sphere touches the
// cell's frustum. Lists keep the global light order, so shading a pixel with its list runs the
// same light loop as shading it with every light, minus lights that contribute exactly zero there
// (the attenuation window is exactly zero at the range): the image is bit-identical.
//
// Conservative by construction: a sphere is kept when its centre is within range (times
// 1 + 1e-3, plus a small absolute margin for float rounding) of every bounding plane, so a light
// is never dropped from a cell where some pixel is closer to it than its range. Directional
// lights and lights without a range are in every list.
#include <cstdint>
#include <string>
#include <vector>

#include "core/plane.h"
#include "rasterizer/view.h"
#include "shading/shading.h"

namespace obscura {
enum class LightCulling : uint8_t { None, Tiled, Clustered };
LightCulling parse_light_culling(const std::string& name);  // Error listing the valid names
const char* light_culling_name(LightCulling c);

// Tiled: 16x16-pixel tiles. Small tiles give tight depth bounds and short lists for lights that
// cover a small part of the screen (Lauritzen's and most engines' choice); at 1920x1080 that is
// 8,160 tiles, so culling 256 lights is ~2 M sphere tests, a fraction of a millisecond per core.
constexpr int kLightTileSize = 16;
// Clustered: 32x32-pixel tiles, 32 exponential depth slices between the scene's nearest and
// farthest depth (Olsson et al. use comparable sizes); lists are built from each tile's 2D list.
constexpr int kClusterTileSize = 32;
constexpr int kClusterSlices = 32;

struct LightLists {
    LightCulling mode = LightCulling::None;
    int width = 0, height = 0;
    int tile = kLightTileSize, tiles_x = 0, tiles_y = 0, slices = 1;
    float slice_near = 0.0f, slice_scale = 0.0f;  // slice = floor(log(z / slice_near) * slice_scale)
    std::vector<uint32_t> begin;                  // cells + 1 offsets into `lights`
    std::vector<uint32_t> lights;                 // light indices, ascending within a cell
    uint32_t light_count = 0;                     // lights in the frame (for mode None)

    int slice_of(float z) const;
    // The lights to evaluate at pixel (x, y), depth z.
    LightSubset at(int x, int y, float z) const {
        if (mode == LightCulling::None) return LightSubset{};
        int cell = (y / tile) * tiles_x + (x / tile);
        if (mode == LightCulling::Clustered) cell = cell * slices + slice_of(z);
        return LightSubset{lights.data() + begin[size_t(cell)], begin[size_t(cell) + 1] - begin[size_t(cell)], false};
    }
    size_t cells() const { return begin.empty() ? 0 : begin.size() - 1; }
};

struct CullStats { uint64_t cells = 0, sphere_tests = 0, list_entries = 0, cells_empty = 0; };

// Tiled lists. `depth` (may be null) is the Z plane: each tile's bounds are the min and max over
// its covered pixels (z < background_depth), and a tile with none gets an empty list. Without a
// depth plane (plain forward shading: nothing is drawn yet) the bounds are [0, infinity).
LightLists build_tiled_light_lists(const View& view, const std::vector<ShadingLight>& lights, const Plane<float>* depth,
                                   float background_depth, CullStats& stats);
// Clustered lists over [z_near, z_far] (the scene's depth range); no depth plane is needed.
LightLists build_clustered_light_lists(const View& view, const std::vector<ShadingLight>& lights, float z_near,
                                       float z_far, CullStats& stats);
// The scene's depth range in this view (corners of its bounds), clamped to [znear, zfar].
void scene_depth_range(const Scene& scene, const View& view, float& z_near, float& z_far);
}  // namespace obscura
