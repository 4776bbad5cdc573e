#include "shading/forward.h"

#include <algorithm>
#include <utility>

#include "core/parallel.h"
#include "gbuffer/fragment_lanes.h"
#include "shading/surface.h"

namespace obscura {
namespace {

// Shades the fragments the rasterizer hands over, eight at a time: each is queued, then a full
// queue (and, at the end of the tile, the rest) gets the attributes the G-buffer would hold from
// fragment_attributes_lanes (the resolve's lane arithmetic) and goes through shade_lanes (the
// lane code deferred shading runs), and the colours are written in queue order, which is
// submission order: a later fragment of a pixel still overwrites an earlier one. Lanes are independent, so a fragment gets the bits deferred
// shading gives the pixel whatever it is queued with.
// Blend: composite over what the colour planes hold with the fragment's alpha (transparency);
// a fragment whose pixel is already queued flushes the queue first, so that it composites over
// the colour of the one before it.
template <bool Blend>
struct ForwardShader {
    const ForwardInputs* in;
    uint64_t shaded = 0, evaluations = 0;
    SurfaceLanes queue{};  // zero-initialised: lanes past `queued` hold defined values
    // The queued fragments (zero-initialised likewise).
    size_t index[kShadeLanes] = {};
    int x[kShadeLanes] = {}, y[kShadeLanes] = {};
    uint32_t triangle[kShadeLanes] = {};
    float b1[kShadeLanes] = {}, b2[kShadeLanes] = {}, inv_w[kShadeLanes] = {};
    uint8_t back_facing[kShadeLanes] = {};
    FragmentAttributes attributes[kShadeLanes] = {};
    int queued = 0;

    void operator()(const raster::Fragment& f) {
        if constexpr (Blend)
            for (int j = 0; j < queued; ++j)
                if (index[j] == f.index) {
                    flush();
                    break;
                }
        index[queued] = f.index;
        x[queued] = f.x;
        y[queued] = f.y;
        triangle[queued] = f.triangle;
        b1[queued] = f.b1;
        b2[queued] = f.b2;
        inv_w[queued] = f.inv_w;
        back_facing[queued] = f.back_facing;
        ++queued;
        ++shaded;
        if (queued == kShadeLanes) flush();
    }
    // Shades and writes the queued fragments; called when the queue is full and after each tile.
    void flush() {
        if (queued == 0) return;
        const ForwardInputs& p = *in;
        fragment_attributes_lanes(*p.scene, *p.view, queued, triangle, b1, b2, inv_w, back_facing, p.background_depth,
                                  attributes);
        for (int j = 0; j < queued; ++j) {
            const FragmentAttributes& a = attributes[j];
            LightSubset subset = p.lists ? p.lists->at(x[j], y[j], a.depth) : LightSubset{};
            queue.set(j, surface_point(*p.view, x[j], y[j], a, p.has_normal, p.has_specular),
                      p.occlusion ? p.occlusion->data[index[j]] : 0.0f, subset);
            evaluations += subset.size(p.lights->size());
        }
        ShadingFlags flags = p.flags;
        flags.specular = p.has_specular;
        float c[3][kShadeLanes] = {};
        shade_lanes(queue, (1u << queued) - 1u, p.ambient, *p.lights, flags, c);
        for (int j = 0; j < queued; ++j)
            for (int k = 0; k < 3; ++k) {
                float& dst = p.colour[k].data[index[j]];
                if constexpr (Blend)
                    dst = attributes[j].alpha * c[k][j] + (1.0f - attributes[j].alpha) * dst;
                else
                    dst = c[k][j];
            }
        queued = 0;
    }
};
}  // namespace

template <raster::DepthTest Mode, bool Blend>
ForwardCounts forward_geometry_pass(const Scene& scene, const View& view, const RasterOptions& options,
                                    const std::vector<uint32_t>* order, VisibilityBuffer& vis, const ForwardInputs& in,
                                    RasterScratch& scratch, const vec3* clear_colour) {
    ForwardCounts out;
    transform_vertices(scene, view, scratch.clip);
    raster::TriangleBins& bins = scratch.bins;
    raster::bin_triangles(scratch.clip, scene.indices, view.width, view.height, view.znear, options, order, bins);
    std::vector<raster::TileCounters> counters(size_t(bins.grid.count()));
    // The shader (and its queue) lives in the tile task; only its counts are kept per tile.
    std::vector<std::pair<uint64_t, uint64_t>> shaded(size_t(bins.grid.count()));
    parallel_for_tiles(bins.grid, [&](const TileRect& r, int tile) {
        raster::TileCounters& c = counters[size_t(tile)];
        if (clear_colour)
            for (int k = 0; k < 3; ++k)
                for (int y = r.y0; y < r.y1; ++y) std::fill_n(in.colour[k].row(y) + r.x0, r.x1 - r.x0, (*clear_colour)[k]);
        if constexpr (Mode == raster::DepthTest::Write) vis.clear_tile(r);
        ForwardShader<Blend> shader{&in};
        bins.for_each_in_tile(tile, [&](const raster::SetupTriangle& t) {
            raster::rasterize_triangle_in_tile<Mode>(t, r, options, vis, c, shader);
        });
        shader.flush();
        shaded[size_t(tile)] = {shader.shaded, shader.evaluations};
    });
    bins.add_setup_stats(out.raster);
    for (size_t t = 0; t < counters.size(); ++t) {
        out.raster.fragments += counters[t].fragments;
        out.raster.depth_passed += counters[t].depth_passed;
        out.shaded += shaded[t].first;
        out.evaluations += shaded[t].second;
    }
    return out;
}

template ForwardCounts forward_geometry_pass<raster::DepthTest::Write, false>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
template ForwardCounts forward_geometry_pass<raster::DepthTest::Visible, false>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
template ForwardCounts forward_geometry_pass<raster::DepthTest::Test, true>(
    const Scene&, const View&, const RasterOptions&, const std::vector<uint32_t>*, VisibilityBuffer&, const ForwardInputs&,
    RasterScratch&, const vec3*);
}  // namespace obscura
