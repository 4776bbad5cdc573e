#pragma once
// What the files of frame/ share and nobody else needs.
#include <string>
#include <vector>

#include "core/frame_graph.h"
#include "gbuffer/gbuffer.h"
#include "rasterizer/rasterizer.h"

namespace obscura::frame_detail {
// G-buffer channel -> the resolve pass that writes it (the plane table's rows whose producer is a
// gbuffer.* pass), in channel order.
struct ChannelResource { Channel channel; std::string pass; };
const std::vector<ChannelResource>& resolve_passes();

// Scans float planes a pass wrote; Error naming the pass, plane and first bad pixel.
void require_finite(const std::string& pass, const std::string& what, const Plane<float>& p);
void count_raster(PassContext& ctx, const RasterStats& rs);
}  // namespace obscura::frame_detail
