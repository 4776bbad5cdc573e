#include "frame/planes.h"

#include "frame/frame.h"

namespace obscura {
namespace {
struct ChannelExtras { Channel channel; const char* kind; const char* producer; PlaneWhen when; const char* unavailable; };
// What the frame adds to each row of gbuffer_channels().
const ChannelExtras kChannelExtras[] = {
    {Channel::Depth, "depth", "gbuffer.Z", PlaneWhen::Always, ""},
    {Channel::Position, "position", "gbuffer.P", PlaneWhen::Always, ""},
    {Channel::Normal, "normal", "gbuffer.N", PlaneWhen::Always, ""},
    {Channel::Albedo, "color", "gbuffer.albedo", PlaneWhen::Always, ""},
    {Channel::Specular, "color", "gbuffer.specular", PlaneWhen::Always, ""},
    {Channel::Shininess, "scalar", "gbuffer.shininess", PlaneWhen::Always, ""},
    {Channel::Id, "id", "gbuffer.id", PlaneWhen::Always, ""},
    {Channel::Overdraw, "count", "rasterize, zprepass or forward", PlaneWhen::Always, ""},
    {Channel::GeometricNormal, "normal", "gbuffer.Ng", PlaneWhen::NormalMap, "needs a material with a normalTexture (without one Ng equals N)"},
    {Channel::Uv, "scalar", "gbuffer.uv", PlaneWhen::Uvs, "needs texture coordinates (TEXCOORD_0), which the scene has not"},
    {Channel::Emission, "color", "gbuffer.emission", PlaneWhen::Emission, "needs an emissive or unlit material, which the scene has not"},
    {Channel::Occlusion, "unit", "gbuffer.occlusion", PlaneWhen::BakedOcclusion, "needs a material with an occlusionTexture, which the scene has not"},
};

PlaneInfo rgb(std::string name, std::string description, std::string producer, PlaneWhen when, std::string unavailable,
              Plane<float>* (*storage)(Frame&, int)) {
    PlaneInfo p;
    p.name = name;
    for (const char* c : {".R", ".G", ".B"}) p.exr_names.push_back(name + c);
    p.type = "float";
    p.bytes_per_pixel = 12;
    p.description = std::move(description);
    p.background = "0";
    p.kind = "color";
    p.producer = std::move(producer);
    p.when = when;
    p.unavailable = std::move(unavailable);
    p.storage = storage;
    return p;
}
PlaneInfo scalar(std::string name, std::string description, std::string kind, std::string producer, PlaneWhen when,
                 std::string unavailable, Plane<float>* (*storage)(Frame&, int)) {
    PlaneInfo p;
    p.name = name;
    p.exr_names = {name};
    p.type = "float";
    p.bytes_per_pixel = 4;
    p.description = std::move(description);
    p.background = "0";
    p.kind = std::move(kind);
    p.producer = std::move(producer);
    p.when = when;
    p.unavailable = std::move(unavailable);
    p.storage = storage;
    return p;
}
}  // namespace

const std::vector<PlaneInfo>& frame_planes() {
    static const std::vector<PlaneInfo> table = [] {
        std::vector<PlaneInfo> v;
        for (const ChannelExtras& e : kChannelExtras) {
            const ChannelInfo& c = channel_info(e.channel);
            PlaneInfo p;
            p.name = c.name;
            p.exr_names.assign(c.exr_names.begin(), c.exr_names.end());
            p.type = c.type;
            p.bytes_per_pixel = size_t(components(e.channel)) * 4;
            p.description = c.description;
            p.background = c.background;
            p.kind = e.kind;
            p.producer = e.producer;
            p.channel = e.channel;
            p.when = e.when;
            p.unavailable = e.unavailable;
            v.push_back(std::move(p));
        }
        const std::string ao_methods = "ao.METHOD";
        v.push_back(scalar("AO", "occluded fraction O in [0, 1] after the blur (0 = open)", "unit", ao_methods, PlaneWhen::AoMethod,
                           "needs an --ao method (and AO.raw a screen-space one)", [](Frame& f, int) { return &f.ao.ao; }));
        v.push_back(scalar("AO.raw", "O before the blur (screen-space methods)", "unit", ao_methods, PlaneWhen::ScreenSpaceAo,
                           "needs an --ao method (and AO.raw a screen-space one)", [](Frame& f, int) { return &f.ao.ao_raw; }));
        v.push_back(scalar("AO.stderr", "standard error of the ray-traced estimate (--ao raytraced)", "scalar", "ao.raytraced",
                           PlaneWhen::RaytracedAo, "needs --ao raytraced", [](Frame& f, int) { return &f.ao_stderr; }));
        PlaneInfo confidence = scalar("AO.confidence", "1 where the depth buffer saw what gtao needs, 0 where hybrid AO traced rays (--ao hybrid)",
                                      "unit", "ao.confidence", PlaneWhen::HybridAo, "needs --ao hybrid", [](Frame& f, int) { return &f.ao_confidence; });
        confidence.background = "1";  // nothing to trace there
        v.push_back(std::move(confidence));
        v.push_back(scalar("AO.rays", "occlusion rays traced at the pixel (adaptive ray-traced AO, or --ao hybrid)", "count",
                           "ao.raytraced or ao.trace", PlaneWhen::AoRays, "needs --ao raytraced with --ao-target-error, or --ao hybrid",
                           [](Frame& f, int) { return &f.ao_rays; }));
        v.push_back(rgb("SSDO.direct", "SSDO: ambient light through unoccluded directions", "ao.ssdo", PlaneWhen::Ssdo,
                        "needs --ao ssdo", [](Frame& f, int k) { return &f.ao.ssdo_direct[k]; }));
        v.push_back(rgb("SSDO.indirect", "SSDO: one indirect bounce", "ao.ssdo", PlaneWhen::Ssdo, "needs --ao ssdo",
                        [](Frame& f, int k) { return &f.ao.ssdo_indirect[k]; }));
        // The deep G-buffer's second layer (--ao-layers 2): written by the rasterizing pass.
        const std::string layers_unavailable = "needs --ao-layers 2 with a screen-space --ao method (and a depth pass: not --pipeline forward)";
        PlaneInfo z2 = scalar("Z2", "second depth layer: view-space depth of the nearest surface at least the layer separation behind Z (--ao-layers 2)",
                              "depth", "rasterize or zprepass", PlaneWhen::AoLayers, layers_unavailable, [](Frame& f, int) { return &f.z2; });
        z2.background = "the view's far value, as Z (also where no second surface exists)";
        v.push_back(std::move(z2));
        PlaneInfo n2 = rgb("N2", "world-space shading normal of the second depth layer, unit, facing the viewer (--ao-layers 2)",
                           "rasterize or zprepass", PlaneWhen::AoLayers, layers_unavailable, [](Frame& f, int k) { return &f.n2[k]; });
        n2.exr_names = {"N2.X", "N2.Y", "N2.Z"};
        n2.kind = "normal";
        n2.background = "0 (also where no second surface exists)";
        v.push_back(std::move(n2));
        PlaneInfo direct = rgb("direct", "direct diffuse light per pixel (SSDO's bounce source)", "direct_light", PlaneWhen::Ssdo,
                               "needs --ao ssdo", [](Frame& f, int k) { return &f.direct[k]; });
        direct.buffer = false;
        v.push_back(std::move(direct));
        return v;
    }();
    return table;
}

const PlaneInfo* find_plane(std::string_view name) {
    for (const PlaneInfo& p : frame_planes())
        if (p.name == name) return &p;
    return nullptr;
}

std::string buffer_table_markdown() {
    std::string s = "| buffer | EXR channels | type | meaning | where nothing is drawn | written by |\n|---|---|---|---|---|---|\n";
    for (const PlaneInfo& p : frame_planes()) {
        if (!p.buffer) continue;
        std::string exr;
        for (const std::string& e : p.exr_names) exr += (exr.empty() ? "" : " ") + e;
        s += "| " + p.name + " | `" + exr + "` | " + p.type + " | " + p.description + " | " + p.background + " | " + p.producer + " |\n";
    }
    return s;
}
}  // namespace obscura
