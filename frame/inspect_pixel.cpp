// Frame::inspect_pixel (--pixel): the pixel's tile replayed after the frame, every pass's
// inputs and outputs there as text, and the material's per-pixel inputs.
#include "frame/frame.h"
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include "core/error.h"
#include "core/parallel.h"
#include "core/random.h"
#include "rasterizer/raster_tiles.h"
#include "shading/surface.h"
#include "gbuffer/fragment_lanes.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "gbuffer/fragment.h"

namespace obscura {
namespace {
std::string fmt3(vec3 v) {
    char b[96];
    std::snprintf(b, sizeof b, "(%.6g, %.6g, %.6g)", double(v.x), double(v.y), double(v.z));
    return b;
}
std::string fmtf(float v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.7g", double(v));
    return b;
}
}  // namespace

// What the material's textures give the visible fragment: the uv, each texture's level of
// detail and filtered texel, the metallic and roughness they make, the normal map's normal.
std::string Frame::material_inputs(uint32_t t, float b1, float b2, bool back_facing) const {
    const Material& m = scene.materials[scene.triangle_material[t]];
    const float b0 = 1.0f - b1 - b2;
    const MaterialSample ms = sample_material(scene, view, t, b0, b1, b2);
    auto fmt4 = [](vec4 v) {
        char b[128];
        std::snprintf(b, sizeof b, "(%.6g, %.6g, %.6g, %.6g)", double(v.x), double(v.y), double(v.z), double(v.w));
        return std::string(b);
    };
    std::string o = "\n[material] '" + m.name + "'" + (m.unlit ? " (KHR_materials_unlit)" : "") + "\n";
    if (!scene.uvs.empty()) {
        char b[64];
        std::snprintf(b, sizeof b, "(%.7g, %.7g)", double(ms.uv.x), double(ms.uv.y));
        o += "  uv " + std::string(b) + " (TEXCOORD_0)\n";
    }
    auto slot_text = [&](const char* what, const TextureSlot& slot, vec4 texel) {
        if (!slot.present() || scene.uvs.empty()) return;
        const Texture& tex = scene.textures[size_t(slot.texture)];
        const float lod = texture_lod(tex, slot, uv_footprint(scene, view, t, b0, b1, b2, slot.texcoord));
        o += "  " + std::string(what) + ": texture " + std::to_string(slot.texture) + " (" + std::to_string(tex.levels[0].width) + "x" +
             std::to_string(tex.levels[0].height) + ", TEXCOORD_" + std::to_string(slot.texcoord) + "), level of detail " + fmtf(lod) +
             ", sampled " + fmt4(texel) + "\n";
    };
    slot_text("baseColorTexture", m.base_color_texture, ms.base_texel);
    o += "  base colour " + fmt4(ms.base_color) + " (factor x COLOR_0 x texture)\n";
    slot_text("metallicRoughnessTexture", m.metallic_roughness_texture, ms.mr_texel);
    if (m.metallic_roughness) o += "  metallic " + fmtf(ms.metallic) + ", roughness " + fmtf(ms.roughness) + " -> k_d " + fmt3(ms.diffuse) +
                                   ", k_s " + fmt3(ms.specular) + ", alpha " + fmtf(ms.shininess) + "\n";
    if (maps_normals(scene, m)) {
        vec3 tangent_space(0.0f);
        const vec3 ng = fragment_normal(scene, view, t, b0, b1, b2, back_facing);
        const vec3 mapped = mapped_normal(scene, view, t, b0, b1, b2, back_facing ? -ng : ng, &tangent_space);
        o += "  normalTexture: tangent-space normal " + fmt3(tangent_space) + " (scale " + fmtf(m.normal_scale) + ", " +
             (scene.tangents.empty() ? "frame from the uv derivatives" : "TANGENT frame") + ") -> N " + fmt3(back_facing ? -mapped : mapped) +
             ", Ng " + fmt3(ng) + "\n";
    }
    if (ms.emission != vec3(0.0f)) o += "  emission " + fmt3(ms.emission) + "\n";
    if (m.occlusion_texture.present() && !scene.uvs.empty()) o += "  baked occlusion " + fmtf(ms.occlusion) + " (strength " + fmtf(m.occlusion_strength) + ")\n";
    return o;
}

std::string Frame::inspect_pixel(int px, int py) const {
    if (px < 0 || py < 0 || px >= settings.width || py >= settings.height)
        throw Error("--pixel " + std::to_string(px) + "," + std::to_string(py) + " is outside the " + std::to_string(settings.width) +
                    "x" + std::to_string(settings.height) + " image");
    const int K = settings.ssaa;
    const int x = px * K, y = py * K;  // the first sample of the pixel
    const size_t i = size_t(y) * size_t(view.width) + size_t(x);
    std::string o = "pixel " + std::to_string(px) + "," + std::to_string(py);
    if (K > 1) o += " (sample " + std::to_string(x) + "," + std::to_string(y) + ", the first of " + std::to_string(K * K) + ")";
    o += ", pipeline " + std::string(pipeline_name(settings.pipeline)) + ", light culling " + light_culling_name(settings.light_culling) + "\n";
    auto material_text = [&](uint32_t t) {
        uint32_t m = scene.triangle_material[t];
        return "triangle " + std::to_string(t) + " (material " + std::to_string(m) + " '" + scene.materials[m].name + "', object " +
               std::to_string(scene.triangle_object[t]) + ")";
    };
    ShadingFlags flags;
    flags.specular = needs.specular;
    flags.spot = needs.spot;
    const bool ssdo_shading = needs.ssdo_shading, ao_shading = needs.ao_shading;
    const float occlusion = ao_shading && !ao.ao.empty() ? ao.ao.data[i] : 0.0f;
    const vec3 ambient_used = ssdo_shading ? vec3(0.0f) : ambient;
    const LightLists* lists = settings.light_culling != LightCulling::None ? &light_lists : nullptr;

    // Replay the pixel's tile: every fragment drawn there, in submission order, through a local
    // depth test that mirrors the pass's (greater 1/w wins, first drawn wins ties).
    struct Drawn { uint32_t triangle; float inv_w, b1, b2; uint8_t back; };
    auto replay = [&](const std::vector<uint32_t>* order, bool transparent) {
        RasterOptions options;
        if (transparent) {
            options.orthographic = view.orthographic;
            apply_surface_raster_state(scene, surface_, options);
        } else {
            raster_options(options, false);
        }
        options.count_fragments = false;
        std::vector<ClipVertex> clip = transform_vertices(scene, view);
        raster::TriangleBins bins = raster::bin_triangles(clip, scene.indices, view.width, view.height, view.znear, options, order);
        std::vector<Drawn> drawn;
        const int tile = (y / kTileSize) * bins.grid.tiles_x + (x / kTileSize);
        VisibilityBuffer scratch;
        scratch.width = view.width;
        raster::TileCounters tc;
        TileRect r{x, y, x + 1, y + 1};  // just the pixel
        bins.for_each_in_tile(tile, [&](const raster::SetupTriangle& t) {
            raster::rasterize_triangle_in_tile<raster::DepthTest::Every>(t, r, options, scratch, tc, [&](const raster::Fragment& f) {
                drawn.push_back({f.triangle, f.inv_w, f.b1, f.b2, f.back_facing});
            });
        });
        return drawn;
    };
    auto shade_fragment = [&](const Drawn& d, vec3 amb, float occ, const LightLists* l) {
        FragmentAttributes a = fragment_attributes(scene, view, d.triangle, d.b1, d.b2, d.inv_w, d.back != 0, gb.background_depth);
        SurfacePoint s = surface_point(view, x, y, a, needs.lights, needs.specular);
        LightSubset subset = l ? l->at(x, y, a.depth) : LightSubset{};
        return shaded_colour(shade_blinn_phong(s, amb, occ, shading_lights, flags, subset));
    };

    const char* raster_pass = settings.pipeline == Pipeline::Deferred ? "rasterize" : settings.pipeline == Pipeline::Forward ? "forward" : "zprepass";
    std::vector<Drawn> drawn = replay(nullptr, false);
    o += "\n[" + std::string(raster_pass) + "] " + std::to_string(drawn.size()) + " fragment(s) drawn here, in submission order\n";
    float best = 0.0f;
    int visible = -1;
    for (size_t k = 0; k < drawn.size(); ++k) {
        const Drawn& d = drawn[k];
        bool passed = d.inv_w > best;
        if (passed) {
            best = d.inv_w;
            visible = int(k);
        }
        o += "  fragment " + std::to_string(k + 1) + ": " + material_text(d.triangle) + ", depth " + fmtf(1.0f / d.inv_w) +
             ", barycentrics (" + fmtf(1.0f - d.b1 - d.b2) + ", " + fmtf(d.b1) + ", " + fmtf(d.b2) + "), depth test " +
             (passed ? "passed" : "failed");
        if (passed && settings.pipeline == Pipeline::Forward) o += ", shaded " + fmt3(shade_fragment(d, ambient, 0.0f, lists));
        o += "\n";
    }
    if (settings.pipeline == Pipeline::ForwardZPrepass)
        o += "\n[forward.shade] second geometry pass: " + std::to_string(drawn.size()) + " fragment(s) rasterized, " +
             (visible >= 0 ? "1 shaded (" + material_text(drawn[size_t(visible)].triangle) + ")" : std::string("none shaded")) + "\n";

    if (visible >= 0) {
        const Drawn& d = drawn[size_t(visible)];
        FragmentAttributes a = fragment_attributes(scene, view, d.triangle, d.b1, d.b2, d.inv_w, d.back != 0, gb.background_depth);
        o += settings.pipeline == Pipeline::Deferred ? "\n[gbuffer] channels at the pixel\n"
                                                     : "\n[attributes] of the visible fragment (what a G-buffer would hold)\n";
        o += "  Z " + fmtf(a.depth) + "  N " + fmt3(a.normal) + "  albedo " + fmt3(a.albedo) + "  specular " + fmt3(a.specular) +
             "  shininess " + fmtf(a.shininess) + "\n";
        if (settings.pipeline == Pipeline::Deferred && gb.compact() && !gb.albedo_srgb8.empty())
            o += "  stored (compact, decoded): Z " + fmtf(gb.depth.data[i]) + "  albedo " + fmt3(compact::decode_rgb8(gb.albedo_srgb8.data[i])) +
                 (gb.normal_oct.empty() ? std::string() : "  N " + fmt3(compact::decode_oct(gb.normal_oct.data[i]))) + "\n";
        else if (settings.pipeline == Pipeline::Deferred && !gb.albedo[0].empty())
            o += "  stored: Z " + fmtf(gb.depth.data[i]) + "  albedo " + fmt3(vec3(gb.albedo[0].data[i], gb.albedo[1].data[i], gb.albedo[2].data[i])) + "\n";
        o += material_inputs(d.triangle, d.b1, d.b2, d.back != 0);
        if (needs.ao) {
            o += "\n[ao." + std::string(ao_method_name(settings.ao.method)) + "] AO " + (ao.ao.empty() ? std::string("(not computed)") : fmtf(ao.ao.data[i]));
            if (!ao.ao_raw.empty()) o += ", before the blur " + fmtf(ao.ao_raw.data[i]);
            if (!ao_confidence.empty() && !ao_rays.empty())
                o += ", confidence " + fmtf(ao_confidence.data[i]) + ", rays traced " + fmtf(ao_rays.data[i]);
            o += "\n";
        }
        LightSubset subset = lists ? lists->at(x, y, a.depth) : LightSubset{};
        if (lists) {
            o += "\n[light_culling." + std::string(light_culling_name(settings.light_culling)) + "] " + std::to_string(subset.count) +
                 " of " + std::to_string(shading_lights.size()) + " lights in this pixel's list:";
            for (uint32_t k = 0; k < subset.count && k < 64; ++k) o += " " + std::to_string(subset.indices[k]);
            o += subset.count > 64 ? " ...\n" : "\n";
        }
        SurfacePoint s = surface_point(view, x, y, a, needs.lights, needs.specular);
        ShadingTerms all = shade_blinn_phong(s, ambient_used, occlusion, shading_lights, flags, subset);
        o += "\n[" + std::string(settings.pipeline == Pipeline::Deferred ? "shade" : settings.pipeline == Pipeline::Forward ? "forward" : "forward.shade") +
             "] ambient " + fmt3(all.ambient) + " (L_a " + fmt3(ambient_used) + ", O " + fmtf(occlusion) + ", baked occlusion " +
             fmtf(s.baked_occlusion) + ")" + (all.emission != vec3(0.0f) ? ", emission " + fmt3(all.emission) : std::string()) + "\n";
        uint32_t zero = 0, n = subset.size(shading_lights.size());
        for (uint32_t k = 0; k < n; ++k) {
            uint32_t li = subset.all ? k : subset.indices[k];
            LightSubset one{&li, 1, false};
            ShadingTerms t = shade_blinn_phong(s, vec3(0.0f), 0.0f, shading_lights, flags, one);
            if (t.diffuse == vec3(0.0f) && t.specular == vec3(0.0f)) {
                ++zero;
                continue;
            }
            o += "  light " + std::to_string(li) + ": diffuse " + fmt3(t.diffuse) + " specular " + fmt3(t.specular) + "\n";
        }
        o += "  " + std::to_string(zero) + " of the " + std::to_string(n) + " lights evaluated contribute nothing here\n";
        o += "  colour " + fmt3(shaded_colour(all)) + "\n";
    } else {
        o += "\n  nothing opaque covers the pixel: background " + fmt3(settings.background) + "\n";
    }
    if (needs.blend) {
        std::vector<Drawn> t = replay(&blend_order_, true);
        o += "\n[transparent] " + std::to_string(t.size()) + " BLEND fragment(s) here, back to front\n";
        for (const Drawn& d : t) {
            FragmentAttributes a = fragment_attributes(scene, view, d.triangle, d.b1, d.b2, d.inv_w, d.back != 0, gb.background_depth);
            bool in_front = d.inv_w > best;
            o += "  " + material_text(d.triangle) + ", depth " + fmtf(1.0f / d.inv_w) + ", alpha " + fmtf(a.alpha) +
                 (in_front ? ", blended: " + fmt3(shade_fragment(d, ambient, 0.0f, settings.light_culling == LightCulling::Clustered ? lists : nullptr))
                           : std::string(", behind the opaque surface")) + "\n";
        }
    }
    const Plane<float>* c = K > 1 ? beauty_ss : beauty;
    if (!c[0].empty()) o += "\n[" + std::string(K > 1 ? "beauty.ss" : "beauty") + "] " + fmt3(vec3(c[0].data[i], c[1].data[i], c[2].data[i])) + "\n";
    if (K > 1 && !beauty[0].empty())
        o += "[ssaa_resolve] mean of " + std::to_string(K * K) + " samples -> beauty " + fmt3(vec3(beauty[0].at(px, py), beauty[1].at(px, py), beauty[2].at(px, py))) + "\n";
    return o;
}
}  // namespace obscura
