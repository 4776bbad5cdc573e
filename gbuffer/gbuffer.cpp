#include "gbuffer/gbuffer.h"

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

namespace {
vec2 interpolate_uv(const Scene& scene, uint32_t t, float b0, float b1, float b2) {
    if (scene.uvs.empty()) return vec2(0.0f);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    return b0 * scene.uvs[v[0]] + b1 * scene.uvs[v[1]] + b2 * scene.uvs[v[2]];
}
}  // namespace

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

namespace {
// Texture level of detail from the ratio of texel area to pixel area of the triangle at this
// depth (a per-pixel version of the per-triangle LOD): lod = 1/2 log2(texels per pixel).
float texture_lod(const Scene& scene, const View& view, uint32_t t, const Texture& tex, float depth) {
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    vec3 e1 = vec3(scene.positions[v[1]] - scene.positions[v[0]]), e2 = vec3(scene.positions[v[2]] - scene.positions[v[0]]);
    vec3 cr = glm::cross(e1, e2);
    float world_area2 = glm::length(cr);
    vec2 u1 = scene.uvs[v[1]] - scene.uvs[v[0]], u2 = scene.uvs[v[2]] - scene.uvs[v[0]];
    float uv_area2 = std::abs(u1.x * u2.y - u1.y * u2.x) * float(tex.levels[0].width) * float(tex.levels[0].height);
    vec3 centre = vec3((scene.positions[v[0]] - view.eye)) ;
    float facing = world_area2 > 0.0f ? std::abs(glm::dot(cr / world_area2, safe_normalize(centre, view.forward))) : 1.0f;
    float ppu = view.pixels_per_unit(depth);
    float pixel_area2 = world_area2 * ppu * ppu * std::max(facing, 0.05f);
    if (!(pixel_area2 > 0.0f) || !(uv_area2 > 0.0f)) return 0.0f;
    return 0.5f * std::log2(uv_area2 / pixel_area2);
}
}  // namespace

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
                if (want_z) gb.depth.data[i] = std::min(depth, gb.background_depth * 0.5f);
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
                    vec3 geometric = safe_normalize(glm::cross(vec3(scene.positions[v[1]] - scene.positions[v[0]]),
                                                               vec3(scene.positions[v[2]] - scene.positions[v[0]])),
                                                    -view.forward);
                    vec3 n = safe_normalize(b0 * scene.normals[v[0]] + b1 * scene.normals[v[1]] + b2 * scene.normals[v[2]], geometric);
                    if (vis.back_facing.data[i]) n = -n;  // glTF: a double-sided back face uses the reversed normal
                    for (int k = 0; k < 3; ++k) gb.normal[k].data[i] = n[k];
                }
                if (want_a) {
                    vec3 a = m.diffuse;
                    if (m.base_color_texture >= 0 && !scene.uvs.empty()) {
                        const Texture& tex = scene.textures[size_t(m.base_color_texture)];
                        a *= vec3(tex.sample(interpolate_uv(scene, t, b0, b1, b2), texture_lod(scene, view, t, tex, depth)));
                    }
                    for (int k = 0; k < 3; ++k) gb.albedo[k].data[i] = std::isfinite(a[k]) ? std::max(a[k], 0.0f) : 0.0f;
                }
                if (want_s)
                    for (int k = 0; k < 3; ++k) gb.specular[k].data[i] = m.specular[k];
                if (want_sh) gb.shininess.data[i] = m.shininess;
                if (want_id) gb.id.data[i] = (scene.triangle_material[t] & 0xffffu) | (scene.triangle_object[t] << 16);
            }
    });
}
}  // namespace obscura
