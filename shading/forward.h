#pragma once
// Forward shading: the rasterizer's fragments shaded at the depth test, through the same lane code
// deferred shading runs (shade_lanes), so a fragment gets the bits deferred shading gives its pixel.
#include <cstdint>
#include <vector>

#include "rasterizer/raster_tiles.h"
#include "rasterizer/rasterizer.h"
#include "shading/light_culling.h"
#include "shading/shading.h"

namespace obscura {
// Everything a forward shading functor needs; one per pass execution.
struct ForwardInputs {
    const Scene* scene = nullptr;
    const View* view = nullptr;
    const std::vector<ShadingLight>* lights = nullptr;
    ShadingFlags flags;
    vec3 ambient{0.0f};
    const Plane<float>* occlusion = nullptr;  // AO at the pixel (forward-zprepass), or none
    const LightLists* lists = nullptr;        // culled lists, or every light
    float background_depth = 1e30f;
    bool has_normal = true, has_specular = true;
    Plane<float>* colour = nullptr;           // R, G, B planes the pass writes
};

struct ForwardCounts {
    RasterStats raster;
    uint64_t shaded = 0, evaluations = 0;
};


// One geometry pass with shading at the depth test: bins `order` (or every triangle), then each
// tile task replays its bins in submission order with its own shader; counts summed in tile order.
// `clear_colour` (the opaque passes): each tile task first sets its tile of the colour planes to
// it, and a pass that writes the visibility buffer (DepthTest::Write) clears its tile of that
// too, while the lines are about to be drawn over (no separate pass over the image).
template <raster::DepthTest Mode, bool Blend>
ForwardCounts forward_geometry_pass(const Scene& scene, const View& view, const RasterOptions& options,
                                    const std::vector<uint32_t>* order, VisibilityBuffer& vis, const ForwardInputs& in,
                                    RasterScratch& scratch, const vec3* clear_colour = nullptr);
// The three the pipelines use (forward.cpp instantiates them).
extern template ForwardCounts forward_geometry_pass<raster::DepthTest::Write, false>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
extern template ForwardCounts forward_geometry_pass<raster::DepthTest::Visible, false>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
extern template ForwardCounts forward_geometry_pass<raster::DepthTest::Test, true>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
}  // namespace obscura
