#include "gbuffer/fragment.h"

#include "gbuffer/fragment_lanes.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace obscura {
vec2 interpolate_uv(const Scene& scene, uint32_t t, float b0, float b1, float b2, int set) {
    const std::vector<vec2>& uvs = set == 1 ? scene.uvs1 : scene.uvs;
    if (uvs.empty()) return vec2(0.0f);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    return b0 * uvs[v[0]] + b1 * uvs[v[1]] + b2 * uvs[v[2]];
}

// The screen-space derivatives of a uv set at the fragment, exactly, from the triangle's plane
// (what a GPU approximates by differencing a 2x2 quad). The pixel's ray is d = P / (P . forward)
// (forward component 1); moving one pixel right changes it by d_x = right 2 tan(fov_x/2) / width
// (down: d_y = -up 2 tan(fov_y/2) / height). The ray meets the plane with normal n through the
// vertices at P = z d with z = (n . p0) / (n . d), so
//   dP/dx = z (d_x - d (n . d_x) / (n . d)),
// which holds both the 1/z shrinking with distance and the 1/cos stretching off axis, at this
// pixel (not at a vertex). uv is affine on the plane: uv = uv0 + b1 u1 + b2 u2 with the
// barycentric gradients grad b1 = (e2 x n) / |n|^2, grad b2 = (n x e1) / |n|^2 (e1, e2 the
// edges from vertex 0, n = e1 x e2), so d uv/dx = u1 (grad b1 . dP/dx) + u2 (grad b2 . dP/dx).
// An edge-on triangle (n . d = 0) has an unbounded footprint: the coarsest level.
UvFootprint uv_footprint(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, int set) {
    const std::vector<vec2>& uvs = set == 1 ? scene.uvs1 : scene.uvs;
    UvFootprint f;
    if (uvs.empty()) return f;
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    const vec3 p0 = view.relative(scene.positions[v[0]]), p1 = view.relative(scene.positions[v[1]]),
               p2 = view.relative(scene.positions[v[2]]);
    const vec3 e1 = p1 - p0, e2 = p2 - p0;
    const vec3 n = glm::cross(e1, e2);
    const float nn = glm::dot(n, n);
    const vec3 p = b0 * p0 + b1 * p1 + b2 * p2;
    const float z = glm::dot(p, view.forward);
    // A parallel projection: every ray runs along forward, and a pixel step moves its origin
    // (right 2 half_x / width) instead of turning it, so dP/dx = o_x - d (n . o_x) / (n . d) with
    // d = forward: the same form without the factor z.
    const bool parallel = view.orthographic;
    const vec3 d = parallel ? view.forward : p / z;
    const float nd = glm::dot(n, d);
    const float unbounded = std::numeric_limits<float>::infinity();
    if (!(nn > 0.0f) || !std::isfinite(nn) || !(std::abs(nd) > 0.0f) || !(z > 0.0f)) {
        f.ddx = f.ddy = vec2(unbounded);
        return f;
    }
    const vec3 grad_b1 = glm::cross(e2, n) / nn, grad_b2 = glm::cross(n, e1) / nn;
    const vec2 u1 = uvs[v[1]] - uvs[v[0]], u2 = uvs[v[2]] - uvs[v[0]];
    auto derivative = [&](vec3 d_pixel) {
        const vec3 dp = parallel ? d_pixel - d * (glm::dot(n, d_pixel) / nd) : z * (d_pixel - d * (glm::dot(n, d_pixel) / nd));
        return u1 * glm::dot(grad_b1, dp) + u2 * glm::dot(grad_b2, dp);
    };
    const float step_x = parallel ? view.half_x : view.tan_half_x, step_y = parallel ? view.half_y : view.tan_half_y;
    f.ddx = derivative(view.right * (2.0f * step_x / float(view.width)));
    f.ddy = derivative(view.up * (-2.0f * step_y / float(view.height)));
    return f;
}

// OpenGL 4.6 section 8.14.1: rho = max(|d(u,v)/dx|, |d(u,v)/dy|) in texels (u = s w, v = t h),
// lambda = log2 rho. The larger axis rather than the area (sqrt of the Jacobian's determinant):
// it is what the spec defines and what GPUs approximate, and it never under-filters a stretched
// footprint (it blurs the short axis instead; anisotropic filtering is out of scope).
float texture_lod(const Texture& tex, const TextureSlot& slot, const UvFootprint& footprint) {
    if (tex.levels.empty()) return 0.0f;
    const vec2 size(float(tex.levels[0].width), float(tex.levels[0].height));
    const vec2 dx = slot.transform.apply_linear(footprint.ddx) * size, dy = slot.transform.apply_linear(footprint.ddy) * size;
    const float rho = std::max(std::sqrt(dx.x * dx.x + dx.y * dx.y), std::sqrt(dy.x * dy.x + dy.y * dy.y));
    if (std::isnan(rho)) return float(tex.levels.size() - 1);
    return std::log2(rho);  // rho = 0: -inf, magnification
}

namespace {
// A slot is read when its texture exists and the scene has its uv set.
bool slot_usable(const Scene& scene, const TextureSlot& slot) {
    return slot.present() && !(slot.texcoord == 1 ? scene.uvs1 : scene.uvs).empty();
}
// The slot's texture at the fragment: its uv set through its transform, at its level of detail.
struct SlotSampler {
    const Scene& scene;
    const View* view;  // null: the finest level (the alpha test)
    uint32_t t;
    float b0, b1, b2;
    UvFootprint footprint[2];
    bool have_footprint[2] = {false, false};
    vec4 operator()(const TextureSlot& slot, float* lod_out = nullptr) {
        const Texture& tex = scene.textures[size_t(slot.texture)];
        const int set = slot.texcoord == 1 ? 1 : 0;
        vec2 uv = interpolate_uv(scene, t, b0, b1, b2, set);
        if (!slot.transform.identity()) uv = slot.transform.apply(uv);
        float lod = 0.0f;
        if (view) {
            if (!have_footprint[set]) {
                footprint[set] = uv_footprint(scene, *view, t, b0, b1, b2, set);
                have_footprint[set] = true;
            }
            lod = texture_lod(tex, slot, footprint[set]);
        }
        if (lod_out) *lod_out = lod;
        return tex.sample(uv, lod, slot.sampler);
    }
};
vec4 vertex_colour(const Scene& scene, uint32_t t, float b0, float b1, float b2) {
    if (scene.colors.empty()) return vec4(1.0f);
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    return b0 * scene.colors[v[0]] + b1 * scene.colors[v[1]] + b2 * scene.colors[v[2]];
}
}  // namespace

vec3 fragment_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, bool back_facing) {
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    vec3 geometric = safe_normalize(glm::cross(vec3(scene.positions[v[1]] - scene.positions[v[0]]),
                                               vec3(scene.positions[v[2]] - scene.positions[v[0]])),
                                    -view.forward);
    vec3 n = safe_normalize(b0 * scene.normals[v[0]] + b1 * scene.normals[v[1]] + b2 * scene.normals[v[2]], geometric);
    return back_facing ? -n : n;
}

// The base colour (factor x COLOR_0 x texture) and the metallic and roughness (factors x the
// metallic-roughness texture's B and G) at the fragment, through the one mapping of
// set_from_metallic_roughness. OBJ materials (no metallic-roughness) multiply k_d only.
MaterialSample sample_material(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2) {
    const Material& m = scene.materials[scene.triangle_material[t]];
    MaterialSample s;
    s.uv = interpolate_uv(scene, t, b0, b1, b2, 0);
    SlotSampler sample{scene, &view, t, b0, b1, b2, {}};
    vec4 base(m.metallic_roughness ? m.base_color : m.diffuse, m.opacity);
    base *= vertex_colour(scene, t, b0, b1, b2);
    if (slot_usable(scene, m.base_color_texture)) {
        s.base_texel = sample(m.base_color_texture, &s.lod);
        base *= s.base_texel;
    }
    s.base_color = base;
    s.metallic = m.metallic;
    s.roughness = m.roughness;
    if (slot_usable(scene, m.metallic_roughness_texture)) {
        s.mr_texel = sample(m.metallic_roughness_texture);
        s.metallic *= s.mr_texel.z;   // B
        s.roughness *= s.mr_texel.y;  // G
    }
    if (m.metallic_roughness) {
        BlinnPhong b = blinn_phong_from_metallic_roughness(vec3(base), s.metallic, s.roughness);
        s.diffuse = b.diffuse;
        s.specular = b.specular;
        s.shininess = b.shininess;
    } else {
        s.diffuse = vec3(base);
        s.specular = m.specular;
        s.shininess = m.shininess;
    }
    if (m.unlit) {
        // KHR_materials_unlit: the base colour is the colour; no light reaches it (k_d = k_s = 0).
        s.emission = vec3(base);
        s.diffuse = s.specular = vec3(0.0f);
    }
    if (m.emits()) {
        vec3 e = m.emissive;
        if (slot_usable(scene, m.emissive_texture)) e *= vec3(sample(m.emissive_texture));
        s.emission += e;
    }
    if (slot_usable(scene, m.occlusion_texture)) {
        // glTF 3.9.3: occluded = lerp(colour, colour x texel.r, strength).
        const float ao = sample(m.occlusion_texture).x;
        s.occlusion = 1.0f + m.occlusion_strength * (ao - 1.0f);
    }
    s.diffuse = finite_albedo(s.diffuse);
    s.specular = finite_albedo(s.specular);
    s.emission = finite_albedo(s.emission);
    s.occlusion = std::isfinite(s.occlusion) ? std::max(s.occlusion, 0.0f) : 1.0f;
    s.alpha = finite_alpha(base.w);
    return s;
}

bool maps_normals(const Scene& scene, const Material& m) { return slot_usable(scene, m.normal_texture); }

// glTF 3.9.3: the texel's rgb in [0, 1] is a tangent-space normal n = (2 rgb - 1) (scale, scale, 1),
// normalised, with x along the tangent T, y along the bitangent B = (N x T) w, z along N.
// With TANGENT: T is the interpolated tangent made orthogonal to N (Gram-Schmidt), w its sign.
// Without: T is dP/du of the triangle (the uv derivatives: [e1 e2] = [dP/du dP/dv] [du; dv]),
// made orthogonal to the interpolated N at this pixel, and w = the sign that makes B point along
// -dP/dv (glTF's v runs down the image, its normal maps' +y up), so mirrored uvs keep their
// handedness. MikkTSpace (what TANGENT usually holds) instead averages the per-triangle frames
// over the vertices a mesh shares, area- and angle-weighted, and interpolates them: on a curved
// mesh with uv seams the two frames differ by the per-triangle facets (normal maps baked against
// MikkTSpace then show faint facet edges here); on a flat, uniformly mapped triangle they agree.
vec3 mapped_normal(const Scene& scene, const View& view, uint32_t t, float b0, float b1, float b2, vec3 ng,
                   vec3* tangent_space) {
    const Material& m = scene.materials[scene.triangle_material[t]];
    if (!maps_normals(scene, m)) return ng;
    SlotSampler sample{scene, &view, t, b0, b1, b2, {}};
    const vec3 rgb = vec3(sample(m.normal_texture));
    const vec3 n_t = safe_normalize((2.0f * rgb - 1.0f) * vec3(m.normal_scale, m.normal_scale, 1.0f), vec3(0, 0, 1));
    if (tangent_space) *tangent_space = n_t;
    const uint32_t* v = &scene.indices[3 * size_t(t)];
    vec3 tangent(0.0f);
    float w = 1.0f;
    if (!scene.tangents.empty()) {
        const vec4 tv = b0 * scene.tangents[v[0]] + b1 * scene.tangents[v[1]] + b2 * scene.tangents[v[2]];
        tangent = vec3(tv);
        w = scene.tangents[v[0]].w < 0.0f ? -1.0f : 1.0f;
    }
    if (glm::dot(tangent, tangent) < 1e-12f) {  // no TANGENT (or a zero one): from the uvs
        const std::vector<vec2>& uvs = m.normal_texture.texcoord == 1 ? scene.uvs1 : scene.uvs;
        const vec3 e1 = view.relative(scene.positions[v[1]]) - view.relative(scene.positions[v[0]]);
        const vec3 e2 = view.relative(scene.positions[v[2]]) - view.relative(scene.positions[v[0]]);
        // The slot's transform turns the uvs; its linear part turns the frame with them.
        const vec2 d1 = m.normal_texture.transform.apply_linear(uvs[v[1]] - uvs[v[0]]);
        const vec2 d2 = m.normal_texture.transform.apply_linear(uvs[v[2]] - uvs[v[0]]);
        const float det = d1.x * d2.y - d2.x * d1.y;
        if (!(std::abs(det) > 0.0f)) return ng;  // degenerate uvs: no frame
        tangent = (e1 * d2.y - e2 * d1.y) / det;
        const vec3 dp_dv = (e2 * d1.x - e1 * d2.x) / det;
        w = glm::dot(glm::cross(ng, tangent), dp_dv) > 0.0f ? -1.0f : 1.0f;
    }
    const vec3 T = safe_normalize(tangent - ng * glm::dot(ng, tangent), vec3(0.0f));
    if (T == vec3(0.0f)) return ng;
    const vec3 B = glm::cross(ng, T) * w;
    return safe_normalize(T * n_t.x + B * n_t.y + ng * n_t.z, ng);
}

float fragment_mask_alpha(const Scene& scene, uint32_t t, float b0, float b1, float b2) {
    const Material& m = scene.materials[scene.triangle_material[t]];
    float alpha = m.opacity * vertex_colour(scene, t, b0, b1, b2).w;
    if (slot_usable(scene, m.base_color_texture)) {
        SlotSampler sample{scene, nullptr, t, b0, b1, b2, {}};
        alpha *= sample(m.base_color_texture).w;
    }
    return alpha;
}

FragmentAttributes fragment_attributes(const Scene& scene, const View& view, uint32_t t, float b1, float b2,
                                       float inv_w, bool back_facing, float background_depth) {
    FragmentAttributes a;
    float b0 = 1.0f - b1 - b2;
    a.depth = fragment_depth(inv_w, background_depth);
    a.normal = fragment_normal(scene, view, t, b0, b1, b2, back_facing);
    const Material& m = scene.materials[scene.triangle_material[t]];
    if (!samples_texture(scene, m)) {
        a.albedo = finite_albedo(m.diffuse);
        a.alpha = finite_alpha(m.opacity);
        a.specular = m.specular;
        a.shininess = m.shininess;
        a.emission = finite_albedo(m.emissive);
        a.occlusion = 1.0f;
        return a;
    }
    MaterialSample s = sample_material(scene, view, t, b0, b1, b2);
    a.albedo = s.diffuse;
    a.alpha = s.alpha;
    a.specular = s.specular;
    a.shininess = s.shininess;
    a.emission = s.emission;
    a.occlusion = s.occlusion;
    if (maps_normals(scene, m)) {
        // The frame of the front side; a back face reverses the whole mapped normal.
        const vec3 front = back_facing ? -a.normal : a.normal;
        const vec3 n = mapped_normal(scene, view, t, b0, b1, b2, front);
        a.normal = back_facing ? -n : n;
    }
    return a;
}

void fragment_attributes_lanes(const Scene& scene, const View& view, int count, const uint32_t (&triangle)[kFragmentLanes],
                               const float (&b1)[kFragmentLanes], const float (&b2)[kFragmentLanes],
                               const float (&inv_w)[kFragmentLanes], const uint8_t (&back_facing)[kFragmentLanes],
                               float background_depth, FragmentAttributes (&out)[kFragmentLanes]) {
    const uint32_t active = count >= kFragmentLanes ? 0xffu : (1u << count) - 1u;
    using namespace simd;
    const i8 tri = load(triangle);
    const f8 zero = splat(0.0f);
    // Per-triangle inputs broadcast into the lanes of each distinct triangle; the material's
    // constants go straight to `out`.
    f8 nrm[3][3] = {{zero, zero, zero}, {zero, zero, zero}, {zero, zero, zero}};  // [vertex][axis]
    uint32_t fallback = 0;
    for (uint32_t pending = active; pending;) {
        const uint32_t t = triangle[__builtin_ctz(pending)];
        const m8 in = tri == splat_i(int32_t(t));
        const uint32_t lanes = movemask(in) & active;
        pending &= ~lanes;
        const uint32_t* v = &scene.indices[3 * size_t(t)];
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) nrm[j][k] = pick(nrm[j][k], scene.normals[v[j]][k], in);
        const Material& m = scene.materials[scene.triangle_material[t]];
        if (samples_texture(scene, m)) {
            fallback |= lanes;
            continue;
        }
        const vec3 albedo = finite_albedo(m.diffuse);  // fragment_albedo without a texture
        const float alpha = finite_alpha(m.opacity);
        for (uint32_t bits = lanes; bits; bits &= bits - 1) {
            FragmentAttributes& a = out[__builtin_ctz(bits)];
            a.albedo = albedo;
            a.alpha = alpha;
            a.specular = m.specular;
            a.shininess = m.shininess;
            a.emission = finite_albedo(m.emissive);
            a.occlusion = 1.0f;
        }
    }
    const f8 vb1 = load(b1), vb2 = load(b2);
    const f8 vb0 = 1.0f - vb1 - vb2;
    f8 n[3];
    fallback |= fragment_normal_lanes(vb0, vb1, vb2, nrm, back_face_flip(back_facing), n) & active;
    float depth[kFragmentLanes], nx[kFragmentLanes], ny[kFragmentLanes], nz[kFragmentLanes];
    store(depth, fragment_depth_lanes(load(inv_w), background_depth));
    store(nx, n[0]);
    store(ny, n[1]);
    store(nz, n[2]);
    for (int j = 0; j < count; ++j) {
        if (fallback >> j & 1u) {
            out[j] = fragment_attributes(scene, view, triangle[j], b1[j], b2[j], inv_w[j], back_facing[j] != 0, background_depth);
            continue;
        }
        out[j].depth = depth[j];
        out[j].normal = vec3(nx[j], ny[j], nz[j]);
    }
}
}  // namespace obscura
