#include "gbuffer/gbuffer.h"

#include "gbuffer/fragment.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "rasterizer/rasterizer.h"
#include "scene/scene.h"

namespace obscura {
const std::vector<ChannelInfo>& gbuffer_channels() {
    static const std::vector<ChannelInfo> table = {
        {Channel::Depth, "Z", {"Z"}, "float", "view-space depth: distance from the camera plane along the viewing direction (OpenEXR's Z)",
         "the view's far value (camera zfar, or twice the distance to the farthest scene corner)", "linear, nearest covered depth black to farthest white; background red"},
        {Channel::Position, "P", {"P.X", "P.Y", "P.Z"}, "float", "world-space position", "0",
         "each axis normalised to the covered pixels' range"},
        {Channel::Normal, "N", {"N.X", "N.Y", "N.Z"}, "float", "world-space shading normal, unit length, facing the viewer", "0",
         "N * 0.5 + 0.5 as RGB"},
        {Channel::Albedo, "albedo", {"albedo.R", "albedo.G", "albedo.B"}, "float", "diffuse reflectance k_d (linear, texture applied)", "0",
         "sRGB-encoded, clamped to [0, 1]"},
        {Channel::Specular, "specular", {"specular.R", "specular.G", "specular.B"}, "float", "specular reflectance k_s (linear)", "0",
         "sRGB-encoded, clamped to [0, 1]"},
        {Channel::Shininess, "shininess", {"shininess"}, "float", "Blinn-Phong exponent alpha", "0", "log2(alpha) / log2(10000)"},
        {Channel::Id, "id", {"id"}, "uint32", "material index in bits 0-15, object index in bits 16-31", "4294967295 (0xffffffff)",
         "a distinct hashed colour per id; background black"},
        {Channel::Overdraw, "overdraw", {"overdraw"}, "uint32", "fragments rasterized at the pixel before the depth test", "0",
         "count / max count, black to white"},
    };
    return table;
}

const ChannelInfo& channel_info(Channel c) { return gbuffer_channels()[size_t(c)]; }
int components(Channel c) { return int(channel_info(c).exr_names.size()); }

void GBuffer::allocate(int w, int h, ChannelSet channels) {
    width = w;
    height = h;
    allocated = {};
    allocate_channel(Channel::Depth);  // every pass reads depth
    for (int c = 0; c < int(Channel::Count); ++c)
        if (channels.has(Channel(c))) allocate_channel(Channel(c));
}

void GBuffer::allocate_channel(Channel c) {
    allocated.add(c);
    auto planes = [&](Plane<float>* p, int n, float fill) {
        for (int k = 0; k < n; ++k) p[k] = Plane<float>(width, height, fill);
    };
    switch (c) {
        case Channel::Depth: depth = Plane<float>(width, height, background_depth); break;
        case Channel::Position: planes(position, 3, 0.0f); break;
        case Channel::Normal: planes(normal, 3, 0.0f); break;
        case Channel::Albedo: planes(albedo, 3, 0.0f); break;
        case Channel::Specular: planes(specular, 3, 0.0f); break;
        case Channel::Shininess: planes(&shininess, 1, 0.0f); break;
        case Channel::Id: id = Plane<uint32_t>(width, height, kNoGeometry); break;
        case Channel::Overdraw: overdraw = Plane<uint32_t>(width, height, 0u); break;
        default: break;
    }
}

const Plane<float>* GBuffer::float_plane(Channel c, int k) const {
    switch (c) {
        case Channel::Depth: return &depth;
        case Channel::Position: return &position[k];
        case Channel::Normal: return &normal[k];
        case Channel::Albedo: return &albedo[k];
        case Channel::Specular: return &specular[k];
        case Channel::Shininess: return &shininess;
        default: return nullptr;
    }
}

const Plane<uint32_t>* GBuffer::uint_plane(Channel c) const {
    return c == Channel::Id ? &id : c == Channel::Overdraw ? &overdraw : nullptr;
}

size_t GBuffer::bytes() const {
    size_t b = depth.bytes() + shininess.bytes() + id.bytes() + overdraw.bytes();
    for (int k = 0; k < 3; ++k) b += position[k].bytes() + normal[k].bytes() + albedo[k].bytes() + specular[k].bytes();
    return b;
}

SurfaceRaster surface_raster_state(const Scene& scene) {
    SurfaceRaster s;
    size_t n = scene.triangle_count();
    s.double_sided.resize(n);
    s.masked.resize(n);
    for (size_t t = 0; t < n; ++t) {
        const Material& m = scene.materials[scene.triangle_material[t]];
        s.double_sided[t] = m.double_sided ? 1 : 0;
        s.masked[t] = m.alpha_mode == AlphaMode::Mask ? 1 : 0;
        s.any_masked = s.any_masked || s.masked[t];
    }
    return s;
}


void apply_surface_raster_state(const Scene& scene, const SurfaceRaster& state, RasterOptions& options) {
    options.double_sided = &state.double_sided;
    if (!state.any_masked) return;  // no MASK material: no alpha test at all
    options.masked = &state.masked;
    options.alpha_test = [&scene](uint32_t t, float b1, float b2) {
        const Material& m = scene.materials[scene.triangle_material[t]];
        float alpha = m.opacity;
        if (m.base_color_texture >= 0)
            alpha *= scene.textures[size_t(m.base_color_texture)].sample(interpolate_uv(scene, t, 1.0f - b1 - b2, b1, b2), 0.0f).w;
        return alpha >= m.alpha_cutoff;
    };
}


void resolve_gbuffer(const Scene& scene, const View& view, const VisibilityBuffer& vis, ChannelSet fill, GBuffer& gb) {
    ChannelSet ch;
    ch.bits = fill.bits & gb.allocated.bits;
    const bool want_z = ch.has(Channel::Depth);
    const bool want_p = ch.has(Channel::Position), want_n = ch.has(Channel::Normal), want_a = ch.has(Channel::Albedo);
    const bool want_s = ch.has(Channel::Specular), want_sh = ch.has(Channel::Shininess), want_id = ch.has(Channel::Id);
    if (ch.has(Channel::Overdraw) && !vis.fragments.empty()) gb.overdraw.data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
    TileGrid grid(gb.width, gb.height);
    parallel_for_tiles(grid, [&](const TileRect& r, int) {
        for (int y = r.y0; y < r.y1; ++y)
            for (int x = r.x0; x < r.x1; ++x) {
                size_t i = size_t(y) * size_t(gb.width) + size_t(x);
                uint32_t t = vis.triangle.data[i];
                if (t == kNoTriangle) continue;
                float b1 = vis.b1.data[i], b2 = vis.b2.data[i], b0 = 1.0f - b1 - b2;
                float depth = 1.0f / vis.inv_w.data[i];
                if (want_z) gb.depth.data[i] = fragment_depth(vis.inv_w.data[i], gb.background_depth);
                const uint32_t* v = &scene.indices[3 * size_t(t)];
                const Material& m = scene.materials[scene.triangle_material[t]];
                if (want_p) {
                    // Interpolate camera-relative positions (precise near the camera), then add the eye in double.
                    vec3 rel = b0 * view.relative(scene.positions[v[0]]) + b1 * view.relative(scene.positions[v[1]]) +
                               b2 * view.relative(scene.positions[v[2]]);
                    dvec3 world = view.eye + dvec3(rel);
                    for (int k = 0; k < 3; ++k) gb.position[k].data[i] = float(world[k]);
                }
                if (want_n) {
                    vec3 n = fragment_normal(scene, view, t, b0, b1, b2, vis.back_facing.data[i] != 0);
                    for (int k = 0; k < 3; ++k) gb.normal[k].data[i] = n[k];
                }
                if (want_a) {
                    float alpha;
                    vec3 a = fragment_albedo(scene, view, t, b0, b1, b2, depth, alpha);
                    for (int k = 0; k < 3; ++k) gb.albedo[k].data[i] = a[k];
                }
                if (want_s)
                    for (int k = 0; k < 3; ++k) gb.specular[k].data[i] = m.specular[k];
                if (want_sh) gb.shininess.data[i] = m.shininess;
                if (want_id) gb.id.data[i] = (scene.triangle_material[t] & 0xffffu) | (scene.triangle_object[t] << 16);
            }
    });
}
}  // namespace obscura
