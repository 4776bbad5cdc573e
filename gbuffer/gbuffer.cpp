#include "gbuffer/gbuffer.h"

#include "gbuffer/fragment.h"
#include "gbuffer/fragment_lanes.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/check.h"
#include "core/error.h"
#include "core/parallel.h"
#include "core/simd.h"
#include "rasterizer/rasterizer.h"
#include "scene/scene.h"

namespace obscura {
const std::vector<ChannelInfo>& gbuffer_channels() {
    static const std::vector<ChannelInfo> table = {
        {Channel::Depth, "Z", {"Z"}, "float", "view-space depth: distance from the camera plane along the viewing direction (OpenEXR's Z)",
         "the view's far value (camera zfar, or twice the distance to the farthest scene corner)", "linear, nearest covered depth black to farthest white; background red"},
        {Channel::Position, "P", {"P.X", "P.Y", "P.Z"}, "float", "world-space position", "0",
         "each axis normalised to the covered pixels' range"},
        {Channel::Normal, "N", {"N.X", "N.Y", "N.Z"}, "float", "world-space shading normal, unit length, facing the viewer (--gbuffer-format compact: stored as N.oct, octahedral 2 x 16-bit; these channels hold its decoded value, what shading reads)", "0",
         "N * 0.5 + 0.5 as RGB"},
        {Channel::Albedo, "albedo", {"albedo.R", "albedo.G", "albedo.B"}, "float", "diffuse reflectance k_d (linear, texture applied; compact: stored as albedo.srgb8, 8-bit sRGB, decoded here)", "0",
         "sRGB-encoded, clamped to [0, 1]"},
        {Channel::Specular, "specular", {"specular.R", "specular.G", "specular.B"}, "float", "specular reflectance k_s (linear; compact: stored as specular.srgb8, 8-bit sRGB, decoded here)", "0",
         "sRGB-encoded, clamped to [0, 1]"},
        {Channel::Shininess, "shininess", {"shininess"}, "float", "Blinn-Phong exponent alpha (compact: an 8-bit code in specular.srgb8's 4th byte, log-spaced over [1, 10000], decoded here)", "0", "log2(alpha) / log2(10000)"},
        {Channel::Id, "id", {"id"}, "uint32", "material index in bits 0-15, object index in bits 16-31", "4294967295 (0xffffffff)",
         "a distinct hashed colour per id; background black"},
        {Channel::Overdraw, "overdraw", {"overdraw"}, "uint32", "fragments rasterized at the pixel before the depth test", "0",
         "count / max count, black to white"},
        {Channel::GeometricNormal, "Ng", {"Ng.X", "Ng.Y", "Ng.Z"}, "float",
         "interpolated vertex normal before the normal map, unit, facing the viewer (scenes with a normal map)", "0",
         "Ng * 0.5 + 0.5 as RGB"},
        {Channel::Uv, "uv", {"uv.U", "uv.V"}, "float", "texture coordinates TEXCOORD_0 (scenes with uvs)", "0",
         "fract(U), fract(V) as red, green"},
        {Channel::Emission, "emission", {"emission.R", "emission.G", "emission.B"}, "float",
         "emitted radiance added to beauty: emissiveFactor x strength x emissiveTexture, or an unlit base colour (emissive scenes)",
         "0", "sRGB-encoded, clamped to [0, 1]"},
        {Channel::Occlusion, "occlusion", {"occlusion"}, "float",
         "baked ambient occlusion of occlusionTexture, 1 + strength (R - 1); multiplies the ambient term (scenes with one)", "1",
         "grey level"},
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

void GBuffer::allocate_channel(Channel c, bool fill) {
    allocated.add(c);
    if (Plane<uint32_t>* p = compact_plane(c)) {  // sized (and filled) as the float planes below
        const uint32_t background = c == Channel::Normal ? compact::kOctZero : 0u;
        if (!fill) p->resize(width, height);
        else if (p->width != width || p->height != height || p->empty()) p->resize(width, height, background);
        return;
    }
    // Only the first allocation of a size fills the plane (with its background, for code that
    // reads before any resolve; in parallel, so the fresh pages are first touched on every
    // thread); later ones keep the last frame's storage (Plane::resize). Without the fill the
    // first write is resolve_gbuffer's, which writes every pixel of a channel it fills,
    // background values included, inside the band task that owns the pixels.
    auto planes = [&](auto* p, int n, auto background) {
        for (int k = 0; k < n; ++k) {
            if (!fill) p[k].resize(width, height);
            else if (p[k].width != width || p[k].height != height || p[k].empty()) p[k].resize(width, height, background);
        }
    };
    switch (c) {
        case Channel::Depth: planes(&depth, 1, background_depth); break;
        case Channel::Position: planes(position, 3, 0.0f); break;
        case Channel::Normal: planes(normal, 3, 0.0f); break;
        case Channel::Albedo: planes(albedo, 3, 0.0f); break;
        case Channel::Specular: planes(specular, 3, 0.0f); break;
        case Channel::Shininess: planes(&shininess, 1, 0.0f); break;
        case Channel::Id: planes(&id, 1, kNoGeometry); break;
        case Channel::Overdraw: overdraw.resize(width, height); break;  // a copy of the rasterizer's counts
        case Channel::GeometricNormal: planes(geometric_normal, 3, 0.0f); break;
        case Channel::Uv: planes(uv, 2, 0.0f); break;
        case Channel::Emission: planes(emission, 3, 0.0f); break;
        case Channel::Occlusion: planes(&occlusion, 1, 1.0f); break;
        default: break;
    }
}

Plane<uint32_t>* GBuffer::compact_plane(Channel c) {
    if (!stored_compact(c)) return nullptr;
    return c == Channel::Normal ? &normal_oct : c == Channel::Albedo ? &albedo_srgb8 : &specular_srgb8;
}

size_t channel_bytes_per_pixel(Channel c, GBufferFormat f) {
    if (f == GBufferFormat::Compact) {
        if (c == Channel::Normal || c == Channel::Albedo || c == Channel::Specular) return 4;
        if (c == Channel::Shininess) return 0;
    }
    return size_t(components(c)) * 4;
}

void decode_channel(const GBuffer& gb, Channel c, GBuffer& out) {
    GBuffer& g = const_cast<GBuffer&>(gb);
    const Plane<uint32_t>* p = g.compact_plane(c);
    if (!p || p->empty()) return;
    switch (c) {
        case Channel::Normal: compact::decode_oct_plane(*p, out.normal); break;
        case Channel::Albedo: compact::decode_rgb8_plane(*p, out.albedo); break;
        case Channel::Specular: compact::decode_rgb8_plane(*p, out.specular); break;
        case Channel::Shininess: compact::decode_shininess8_plane(*p, out.shininess); break;
        default: break;
    }
}

GBuffer decoded_gbuffer(const GBuffer& gb) {
    GBuffer out = gb;
    out.format = GBufferFormat::Full;
    out.normal_oct = {};
    out.albedo_srgb8 = {};
    out.specular_srgb8 = {};
    for (Channel c : {Channel::Normal, Channel::Albedo, Channel::Specular, Channel::Shininess})
        if (gb.allocated.has(c)) decode_channel(gb, c, out);
    return out;
}

const Plane<float>* GBuffer::float_plane(Channel c, int k) const {
    switch (c) {
        case Channel::Depth: return &depth;
        case Channel::Position: return &position[k];
        case Channel::Normal: return &normal[k];
        case Channel::Albedo: return &albedo[k];
        case Channel::Specular: return &specular[k];
        case Channel::Shininess: return &shininess;
        case Channel::GeometricNormal: return &geometric_normal[k];
        case Channel::Uv: return &uv[k];
        case Channel::Emission: return &emission[k];
        case Channel::Occlusion: return &occlusion;
        default: return nullptr;
    }
}

const Plane<uint32_t>* GBuffer::uint_plane(Channel c) const {
    return c == Channel::Id ? &id : c == Channel::Overdraw ? &overdraw : nullptr;
}

size_t GBuffer::bytes() const {
    size_t b = depth.bytes() + shininess.bytes() + id.bytes() + overdraw.bytes();
    for (int k = 0; k < 3; ++k)
        b += position[k].bytes() + normal[k].bytes() + albedo[k].bytes() + specular[k].bytes() + geometric_normal[k].bytes() +
             emission[k].bytes();
    b += uv[0].bytes() + uv[1].bytes() + occlusion.bytes();
    b += normal_oct.bytes() + albedo_srgb8.bytes() + specular_srgb8.bytes();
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
        return fragment_mask_alpha(scene, t, 1.0f - b1 - b2, b1, b2) >= m.alpha_cutoff;
    };
}


namespace gbuffer_detail {
// What one resolve writes: the channels asked for, and per material the values that do not vary
// over a triangle. The visibility buffer it reads is an argument of resolve_pixel and
// resolve_block: the screen's, or a tile-local one (TileResolver), with its own index vi of the
// pixel whose G-buffer index is i.
struct Resolve {
    const Scene& scene;
    const View& view;
    GBuffer& gb;
    bool z, p, n, a, s, sh, id;
    bool ng, uv, em, occ;  // the channels only textured scenes have: resolved pixel by pixel
    // Per material: fragment_albedo's result for an untextured material (k_d made finite and
    // non-negative, the same code), and whether the albedo needs the per-pixel texture lookup.
    std::vector<vec3> flat_albedo;
    std::vector<uint8_t> textured;
    // --gbuffer-format compact: n, a, s and sh store codes (gbuffer/compact.h) instead of floats;
    // per material the codes of the untextured constants, and specular's word is written whole
    // when either of its two channels is asked for.
    bool compact = false;
    std::vector<uint32_t> flat_albedo_code, flat_specular_code;
};

// One pixel, the reference: every channel of `r` from fragment.h's functions; the background
// where no triangle covers it. The 8-wide loop below hands this the pixels it does not do itself.
void resolve_pixel(const Resolve& r, const VisibilityBuffer& vis, size_t vi, size_t i) {
    const Scene& scene = r.scene;
    GBuffer& gb = r.gb;
    const uint32_t t = vis.triangle.data[vi];
    if (t == kNoTriangle) {
        if (r.z) gb.depth.data[i] = gb.background_depth;
        if (r.compact) {
            if (r.n) gb.normal_oct.data[i] = compact::kOctZero;
            if (r.a) gb.albedo_srgb8.data[i] = 0;
            if (r.s || r.sh) gb.specular_srgb8.data[i] = 0;
        }
        for (int k = 0; k < 3 && !r.compact; ++k) {
            if (r.p) gb.position[k].data[i] = 0.0f;
            if (r.n) gb.normal[k].data[i] = 0.0f;
            if (r.a) gb.albedo[k].data[i] = 0.0f;
            if (r.s) gb.specular[k].data[i] = 0.0f;
        }
        if (r.sh && !r.compact) gb.shininess.data[i] = 0.0f;
        for (int k = 0; k < 3 && r.compact; ++k)
            if (r.p) gb.position[k].data[i] = 0.0f;
        if (r.id) gb.id.data[i] = kNoGeometry;
        for (int k = 0; k < 3; ++k) {
            if (r.ng) gb.geometric_normal[k].data[i] = 0.0f;
            if (r.em) gb.emission[k].data[i] = 0.0f;
        }
        if (r.uv) gb.uv[0].data[i] = gb.uv[1].data[i] = 0.0f;
        if (r.occ) gb.occlusion.data[i] = 1.0f;
        return;
    }
    const float b1 = vis.b1.data[vi], b2 = vis.b2.data[vi], b0 = 1.0f - b1 - b2;
    if (r.z) gb.depth.data[i] = fragment_depth(vis.inv_w.data[vi], gb.background_depth);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    const Material& m = scene.materials[scene.triangle_material[t]];
    if (r.p) {
        // Interpolate camera-relative positions (precise near the camera), then add the eye in double.
        vec3 rel = b0 * r.view.relative(scene.positions[v[0]]) + b1 * r.view.relative(scene.positions[v[1]]) +
                   b2 * r.view.relative(scene.positions[v[2]]);
        dvec3 world = r.view.eye + dvec3(rel);
        for (int k = 0; k < 3; ++k) gb.position[k].data[i] = float(world[k]);
    }
    if (r.n || r.ng) {
        const bool back = vis.back_facing.data[vi] != 0;
        const vec3 ng = fragment_normal(scene, r.view, t, b0, b1, b2, back);
        if (r.ng)
            for (int k = 0; k < 3; ++k) gb.geometric_normal[k].data[i] = ng[k];
        if (r.n) {
            // The normal map works in the front side's frame; a back face reverses the result
            // (as fragment_attributes does).
            vec3 n = ng;
            if (maps_normals(scene, m)) {
                const vec3 mapped = mapped_normal(scene, r.view, t, b0, b1, b2, back ? -ng : ng);
                n = back ? -mapped : mapped;
            }
            if (r.compact)
                gb.normal_oct.data[i] = compact::encode_oct(n);
            else
                for (int k = 0; k < 3; ++k) gb.normal[k].data[i] = n[k];
        }
    }
    if (r.uv) {
        const vec2 uv = interpolate_uv(scene, t, b0, b1, b2, 0);
        gb.uv[0].data[i] = uv.x;
        gb.uv[1].data[i] = uv.y;
    }
    if (r.em || r.occ) {
        vec3 emission = finite_albedo(m.emissive);
        float occlusion = 1.0f;
        if (r.textured[scene.triangle_material[t]]) {
            MaterialSample ms = sample_material(scene, r.view, t, b0, b1, b2);
            emission = ms.emission;
            occlusion = ms.occlusion;
        }
        for (int k = 0; k < 3; ++k)
            if (r.em) gb.emission[k].data[i] = emission[k];
        if (r.occ) gb.occlusion.data[i] = occlusion;
    }
    if (r.a || r.s || r.sh) {
        // Untextured: the material's constants (what the 8-wide loop stores); textured: the
        // per-pixel mapping of the sampled inputs.
        vec3 albedo = r.flat_albedo[scene.triangle_material[t]], specular = m.specular;
        float shininess = m.shininess;
        if (r.textured[scene.triangle_material[t]]) {
            MaterialSample ms = sample_material(scene, r.view, t, b0, b1, b2);
            albedo = ms.diffuse;
            specular = ms.specular;
            shininess = ms.shininess;
        }
        if (r.compact) {
            if (r.a) gb.albedo_srgb8.data[i] = compact::encode_rgb8(albedo);
            if (r.s || r.sh) gb.specular_srgb8.data[i] = compact::encode_specular(specular, shininess);
        } else {
            for (int k = 0; k < 3; ++k) {
                if (r.a) gb.albedo[k].data[i] = albedo[k];
                if (r.s) gb.specular[k].data[i] = specular[k];
            }
            if (r.sh) gb.shininess.data[i] = shininess;
        }
    }
    if (r.id) gb.id.data[i] = (scene.triangle_material[t] & 0xffffu) | (scene.triangle_object[t] << 16);
}

inline void store(Plane<float>& p, size_t i, simd::f8 v) { simd::store(&p.data[i], v); }

// Pixels i..i+7 of one row, 8 lanes at a time (core/simd.h), the same arithmetic as resolve_pixel
// operation for operation (no FMA, same order), so the same bits: the per-triangle inputs are
// broadcast into the lanes of each distinct triangle of the 8 (usually one to three), then the
// per-pixel arithmetic runs once for all lanes. Lanes whose normal needs the geometric fallback
// (interpolated normals cancel) or whose material is textured go to resolve_pixel afterwards.
void resolve_block(const Resolve& r, const VisibilityBuffer& vis, size_t vi, size_t i) {
    const Scene& scene = r.scene;
    GBuffer& gb = r.gb;
    using simd::f8;
    using simd::i8;
    using simd::m8;
    const i8 tri = simd::load(&vis.triangle.data[vi]);
    const i8 none = simd::splat_i(int32_t(kNoTriangle));
    const uint32_t covered = ~simd::movemask(tri == none) & 0xffu;
    const f8 zero = simd::splat(0.0f);
    if (!covered) {
        if (r.z) store(gb.depth, i, simd::splat(gb.background_depth));
        if (r.compact) {
            if (r.n) simd::store(&gb.normal_oct.data[i], simd::splat_i(int32_t(compact::kOctZero)));
            if (r.a) simd::store(&gb.albedo_srgb8.data[i], simd::splat_i(0));
            if (r.s || r.sh) simd::store(&gb.specular_srgb8.data[i], simd::splat_i(0));
            for (int k = 0; k < 3; ++k)
                if (r.p) store(gb.position[k], i, zero);
        } else {
            for (int k = 0; k < 3; ++k) {
                if (r.p) store(gb.position[k], i, zero);
                if (r.n) store(gb.normal[k], i, zero);
                if (r.a) store(gb.albedo[k], i, zero);
                if (r.s) store(gb.specular[k], i, zero);
            }
            if (r.sh) store(gb.shininess, i, zero);
        }
        if (r.id) simd::store(&gb.id.data[i], none);
        if (r.ng || r.uv || r.em || r.occ)
            for (int j = 0; j < 8; ++j) resolve_pixel(r, vis, vi + size_t(j), i + size_t(j));
        return;
    }
    // Per-triangle inputs, lane by lane (uncovered lanes keep 0).
    f8 nrm[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};  // [vertex][axis]
    f8 rel[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};
    f8 alb[3] = {zero, zero, zero}, spec[3] = {zero, zero, zero}, shin = zero;
    i8 ids = none;
    i8 alb_code = simd::splat_i(0), spec_code = simd::splat_i(0);  // compact: the materials' codes
    uint32_t fallback = 0;
    for (uint32_t pending = covered; pending;) {
        const uint32_t t = vis.triangle.data[vi + size_t(__builtin_ctz(pending))];
        const m8 in = tri == simd::splat_i(int32_t(t));
        const uint32_t lanes = simd::movemask(in);
        pending &= ~lanes;
        const uint32_t* v = &scene.indices[3 * size_t(t)];
        const uint32_t mi = scene.triangle_material[t];
        if (r.n)
            for (int j = 0; j < 3; ++j)
                for (int k = 0; k < 3; ++k) nrm[j][k] = pick(nrm[j][k], scene.normals[v[j]][k], in);
        if (r.p)
            for (int j = 0; j < 3; ++j) {
                const vec3 p = r.view.relative(scene.positions[v[j]]);
                for (int k = 0; k < 3; ++k) rel[j][k] = pick(rel[j][k], p[k], in);
            }
        if (r.a && !r.compact)
            for (int k = 0; k < 3; ++k) alb[k] = pick(alb[k], r.flat_albedo[mi][k], in);
        if ((r.a || r.s || r.sh || r.n) && r.textured[mi]) fallback |= lanes;
        const Material& m = scene.materials[mi];
        if (r.s && !r.compact)
            for (int k = 0; k < 3; ++k) spec[k] = pick(spec[k], m.specular[k], in);
        if (r.sh && !r.compact) shin = pick(shin, m.shininess, in);
        if (r.compact && r.a) alb_code = simd::select(in, simd::splat_i(int32_t(r.flat_albedo_code[mi])), alb_code);
        if (r.compact && (r.s || r.sh)) spec_code = simd::select(in, simd::splat_i(int32_t(r.flat_specular_code[mi])), spec_code);
        if (r.id) {
            const uint32_t id = (mi & 0xffffu) | (scene.triangle_object[t] << 16);
            ids = simd::select(in, simd::splat_i(int32_t(id)), ids);
        }
    }
    const m8 cover = tri != none;
    const f8 b1 = simd::load(&vis.b1.data[vi]), b2 = simd::load(&vis.b2.data[vi]);
    const f8 b0 = 1.0f - b1 - b2;
    if (r.z) {  // fragment_depth: min(1 / (1/w), background / 2), the background where uncovered
        const f8 z = fragment_depth_lanes(simd::load(&vis.inv_w.data[vi]), gb.background_depth);
        store(gb.depth, i, simd::select(cover, z, simd::splat(gb.background_depth)));
    }
    if (r.p) {  // eye + dvec3(rel) in double, then float; 0 where uncovered
        for (int k = 0; k < 3; ++k) {
            const f8 x = interpolate_lanes(b0, b1, b2, rel, k);
            const simd::d4 eye = simd::splat_d(r.view.eye[k]);
            simd::d4 lo, hi;
            simd::widen(x, lo, hi);
            store(gb.position[k], i, simd::keep(cover, simd::narrow(eye + lo, eye + hi)));
        }
    }
    if (r.n) {  // safe_normalize of the interpolated normal; reversed on back faces; 0 where uncovered
        f8 n[3];
        fallback |= covered & fragment_normal_lanes(b0, b1, b2, nrm, back_face_flip(&vis.back_facing.data[vi]), n);
        if (r.compact) {
            f8 kept[3];
            for (int k = 0; k < 3; ++k) kept[k] = simd::keep(cover, n[k]);
            simd::store(&gb.normal_oct.data[i], compact::encode_oct_lanes(kept));
        } else {
            for (int k = 0; k < 3; ++k) store(gb.normal[k], i, simd::keep(cover, n[k]));
        }
    }
    if (r.compact) {
        if (r.a) simd::store(&gb.albedo_srgb8.data[i], alb_code);
        if (r.s || r.sh) simd::store(&gb.specular_srgb8.data[i], spec_code);
    } else {
        for (int k = 0; k < 3; ++k) {
            if (r.a) store(gb.albedo[k], i, alb[k]);
            if (r.s) store(gb.specular[k], i, spec[k]);
        }
        if (r.sh) store(gb.shininess, i, shin);
    }
    if (r.id) simd::store(&gb.id.data[i], ids);
    // The channels of textured scenes go pixel by pixel (every pixel, for their backgrounds).
    if (r.ng || r.uv || r.em || r.occ) fallback = 0xffu;
    for (uint32_t bits = fallback; bits; bits &= bits - 1) {
        const size_t j = size_t(__builtin_ctz(bits));
        resolve_pixel(r, vis, vi + j, i + j);
    }
}

// Pixels x0..x1-1 of row y, element vrow + x of the visibility buffer and grow + x of the G-buffer
// (bases as VisibilityBuffer::row_index): 8-pixel blocks from x0, the rest one by one. Rows split
// at multiples of 8 (tile edges) give the same partition into blocks as the whole row.
inline void resolve_span(const Resolve& r, const VisibilityBuffer& vis, size_t vrow, size_t grow, int x0, int x1) {
    int x = x0;
    for (; x + 8 <= x1; x += 8) resolve_block(r, vis, vrow + size_t(x), grow + size_t(x));
    for (; x < x1; ++x) resolve_pixel(r, vis, vrow + size_t(x), grow + size_t(x));
}

void prepare(Resolve& r) {
    const Scene& scene = r.scene;
    r.flat_albedo.resize(scene.materials.size());
    r.textured.resize(scene.materials.size());
    for (size_t m = 0; m < scene.materials.size(); ++m) {
        const Material& mat = scene.materials[m];
        r.textured[m] = samples_texture(scene, mat);
        r.flat_albedo[m] = finite_albedo(mat.diffuse);  // fragment_albedo without a texture
    }
    r.compact = r.gb.compact();
    if (r.compact) {
        r.flat_albedo_code.resize(scene.materials.size());
        r.flat_specular_code.resize(scene.materials.size());
        for (size_t m = 0; m < scene.materials.size(); ++m) {
            r.flat_albedo_code[m] = compact::encode_rgb8(r.flat_albedo[m]);
            r.flat_specular_code[m] = compact::encode_specular(scene.materials[m].specular, scene.materials[m].shininess);
        }
    }
}

// The same resolve writing into another G-buffer (a tile's row staging).
Resolve rebind(const Resolve& p, GBuffer& gb) {
    return Resolve{p.scene, p.view, gb, p.z, p.p, p.n, p.a, p.s, p.sh, p.id, p.ng, p.uv, p.em, p.occ, p.flat_albedo, p.textured,
                   p.compact, p.flat_albedo_code, p.flat_specular_code};
}

// One row of a plane from the row staging to the screen: with non-temporal stores when asked and
// the destination is 32-byte aligned whole vectors (the bits are the same; only the cache differs).
void copy_row(uint32_t* dst, const uint32_t* src, int n, bool stream) {
    if (stream && (reinterpret_cast<uintptr_t>(dst) & 31) == 0 && n % 8 == 0) {
        for (int j = 0; j < n; j += 8) simd::stream_copy32(dst + j, src + j);
        return;
    }
    std::memcpy(dst, src, size_t(n) * sizeof(uint32_t));
}

Resolve make_resolve(const Scene& scene, const View& view, ChannelSet fill, GBuffer& gb) {
    ChannelSet ch;
    ch.bits = fill.bits & gb.allocated.bits;
    return Resolve{scene, view, gb, ch.has(Channel::Depth), ch.has(Channel::Position), ch.has(Channel::Normal),
              ch.has(Channel::Albedo), ch.has(Channel::Specular), ch.has(Channel::Shininess), ch.has(Channel::Id),
              ch.has(Channel::GeometricNormal), ch.has(Channel::Uv), ch.has(Channel::Emission), ch.has(Channel::Occlusion), {}, {},
              false, {}, {}};  // the per-material tables and the format: prepare()
}
}  // namespace gbuffer_detail
using namespace gbuffer_detail;

TileResolver::TileResolver(const Scene& scene, const View& view, ChannelSet fill, GBuffer& gb, TileGBuffers& staging, bool stream)
    : r_(std::make_unique<Resolve>(make_resolve(scene, view, fill, gb))), gb_(gb), staging_(staging), stream_(stream) {
    OBSCURA_CHECK(!fill.has(Channel::Overdraw), "the overdraw channel is the rasterizer's fragment counts, not a resolve");
    prepare(*r_);
    live_.bits = fill.bits & gb.allocated.bits;
    per_thread_ = std::make_unique<tbb::enumerable_thread_specific<TileThread>>();
}
TileResolver::~TileResolver() = default;
TileResolver::TileThread::~TileThread() = default;

void TileResolver::resolve(const VisibilityBuffer& tile, const TileRect& rect) const {
    // Each row of the tile is resolved into a one-row staging G-buffer (a few KiB, in L1) and then
    // copied plane by plane to the screen's planes: each plane's row is one contiguous run of whole
    // cache lines, which non-temporal stores write without reading them first, where 14 planes
    // written 8 pixels at a time would interleave 14 partial lines.
    GBuffer& row = staging_.local();
    ChannelSet want = live_;
    want.add(Channel::Depth);  // GBuffer::allocate always has it
    if (row.width != kTileSize || row.height != 1 || row.allocated.bits != want.bits || row.format != gb_.format) {
        row.format = gb_.format;  // compact: the staging row holds the codes the screen's planes do
        row.allocate(kTileSize, 1, live_);
    }
    row.background_depth = gb_.background_depth;
    TileThread& th = per_thread_->local();
    if (!th.r) {
        th.r = std::make_unique<Resolve>(rebind(*r_, row));
        // Every live plane as (screen plane, staging row), once per thread and frame.
        for (int c = 0; c < int(Channel::Count); ++c) {
            if (!live_.has(Channel(c))) continue;
            if (row.stored_compact(Channel(c))) {
                // Shininess shares specular's word: one copy when both are live.
                if (Channel(c) == Channel::Shininess && live_.has(Channel::Specular)) continue;
                th.planes.push_back({gb_.compact_plane(Channel(c))->data.data(), row.compact_plane(Channel(c))->data.data()});
                continue;
            }
            if (const Plane<uint32_t>* u = row.uint_plane(Channel(c))) {
                th.planes.push_back({const_cast<uint32_t*>(gb_.uint_plane(Channel(c))->data.data()), u->data.data()});  // gb_ is ours to write
                continue;
            }
            for (int k = 0; k < components(Channel(c)); ++k)
                th.planes.push_back({reinterpret_cast<uint32_t*>(const_cast<float*>(gb_.float_plane(Channel(c), k)->data.data())),
                                     reinterpret_cast<const uint32_t*>(row.float_plane(Channel(c), k)->data.data())});
        }
    }
    // The tile's first pixel of each row is a multiple of 8 (kTileSize is), so resolve_span cuts
    // the row into the blocks resolve_gbuffer's whole-row walk makes: the same bits.
    const int n = rect.x1 - rect.x0;
    for (int y = rect.y0; y < rect.y1; ++y) {
        resolve_span(*th.r, tile, tile.row_index(y), size_t(0) - size_t(rect.x0), rect.x0, rect.x1);
        const size_t dst = size_t(y) * size_t(gb_.width) + size_t(rect.x0);
        for (const auto& [to, from] : th.planes) copy_row(to + dst, from, n, stream_);
    }
    if (stream_) simd::store_fence();  // the streamed lines reach memory before the task says it is done
}

void resolve_gbuffer(const Scene& scene, const View& view, const VisibilityBuffer& vis, ChannelSet fill, GBuffer& gb) {
    Resolve r = make_resolve(scene, view, fill, gb);
    prepare(r);
    ChannelSet ch;
    ch.bits = fill.bits & gb.allocated.bits;
    if (ch.has(Channel::Overdraw) && !vis.fragments.empty()) gb.overdraw.data.assign(vis.fragments.data.begin(), vis.fragments.data.end());
    // Every pixel is a pure function of the visibility buffer, so any partition gives the same
    // planes; whole rows (bands of kBandRows) read and write each plane contiguously, which the
    // hardware prefetchers follow far better than 64-pixel tile rows of 16 planes.
    constexpr int kBandRows = 8;
    parallel_for_each_index((gb.height + kBandRows - 1) / kBandRows, [&](int band) {
        for (int y = band * kBandRows; y < std::min(gb.height, (band + 1) * kBandRows); ++y)
            resolve_span(r, vis, vis.row_index(y), size_t(y) * size_t(gb.width), 0, gb.width);
    });
}
}  // namespace obscura
