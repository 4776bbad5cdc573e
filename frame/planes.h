#pragma once
// The one table of the per-pixel planes a frame can produce: the G-buffer channels (gbuffer.h's
// channel table, with what only the frame knows: who writes them and when they exist), the AO
// planes, SSDO's planes and the direct light SSDO bounces. The graph's resources, --buffers
// (names, help, "all", the reasons a buffer cannot be made), buffers.exr's extra planes, the
// up-front memory check, the inspector's display kinds and the README's buffer table all come
// from it.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/plane.h"
#include "gbuffer/gbuffer.h"

namespace obscura {
class Frame;

// When a frame can produce the plane (frame_rules()); the frame decides from its settings and scene.
enum class PlaneWhen : uint8_t {
    Always,
    AoMethod,        // any --ao method
    ScreenSpaceAo,   // a screen-space --ao method (not raytraced)
    RaytracedAo,     // --ao raytraced
    AoRays,          // --ao raytraced --ao-target-error E, or --ao hybrid (the rays traced per pixel)
    Ssdo,            // --ao ssdo
    HybridAo,        // --ao hybrid
    NormalMap,       // a drawn material with a normalTexture
    Uvs,             // TEXCOORD_0
    Emission,        // a drawn emissive or unlit material
    BakedOcclusion,  // a drawn material with an occlusionTexture
    AoLayers,        // --ao-layers 2 with a screen-space --ao method and a depth pass (not --pipeline forward)
};

struct PlaneInfo {
    std::string name;                    // the graph's resource and the --buffers name
    std::vector<std::string> exr_names;  // one per component, in buffers.exr
    std::string type;                    // of each component: "float" or "uint32"
    size_t bytes_per_pixel = 0;          // all components
    std::string description;
    std::string background;              // the value where no triangle covers the pixel
    std::string kind;                    // how the inspector shows it: color, normal, unit, position, depth, id, count, scalar
    std::string producer;                // the pass that writes it
    std::optional<Channel> channel;      // the G-buffer channel it is, if any
    PlaneWhen when = PlaneWhen::Always;
    bool buffer = true;                  // a --buffers name (false: only an input of another pass)
    std::string unavailable;             // why a frame cannot produce it, when `when` does not hold
    // For the planes outside the G-buffer: component k in the frame's storage.
    Plane<float>* (*storage)(Frame&, int k) = nullptr;

    int components() const { return int(exr_names.size()); }
    // The graph resource's element type: "float3" for three components, else the component type.
    std::string resource_type() const { return components() == 3 ? type + "3" : type; }
};
const std::vector<PlaneInfo>& frame_planes();
const PlaneInfo* find_plane(std::string_view name);  // null when there is none

// README.md's buffer table (markdown), from frame_planes(); a test keeps the README in step.
std::string buffer_table_markdown();
}  // namespace obscura
