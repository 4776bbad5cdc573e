// glTF 2.0 materials (section 3.9) mapped to Obscura's Blinn-Phong inputs; ARCHITECTURE.md,
// "Materials", has the whole mapping and the reason for each choice.
#include "scene/gltf_materials.h"

#include <tiny_gltf.h>

#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <utility>

#include "core/encoding.h"
#include "core/error.h"
#include "scene/scene.h"
#include "scene/texture_limits.h"

namespace obscura {
namespace {

// The sRGB transfer function's inverse in double, rounded once to float.
float srgb_to_linear(double c) { return float(srgb_decode(c)); }

Wrap wrap_mode(int gl) {
    if (gl == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return Wrap::ClampToEdge;
    if (gl == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return Wrap::MirroredRepeat;
    return Wrap::Repeat;
}
MinFilter min_filter(int gl) {
    switch (gl) {
        case TINYGLTF_TEXTURE_FILTER_NEAREST: return MinFilter::Nearest;
        case TINYGLTF_TEXTURE_FILTER_LINEAR: return MinFilter::Linear;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_NEAREST: return MinFilter::NearestMipmapNearest;
        case TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_NEAREST: return MinFilter::LinearMipmapNearest;
        case TINYGLTF_TEXTURE_FILTER_NEAREST_MIPMAP_LINEAR: return MinFilter::NearestMipmapLinear;
        default: return MinFilter::LinearMipmapLinear;  // LINEAR_MIPMAP_LINEAR, or undefined
    }
}

double number(const tinygltf::Value& v, double fallback) { return v.IsNumber() ? v.GetNumberAsDouble() : fallback; }

struct MaterialLoader {
    const std::string& path;
    const tinygltf::Model& model;
    Scene& scene;
    std::map<std::pair<int, bool>, int> texture_of_image;  // (glTF image, sRGB) -> Scene::textures index
    std::set<int> warned_images;
    uint64_t texture_limit = 0;       // scene_texture_limit()
    uint64_t texture_bytes_used = 0;  // of scene.textures
    std::map<std::string, std::vector<size_t>> ignored_extensions;  // name -> materials using it

    void warn(const std::string& what) const { std::cerr << "obscura: warning: " << path << ": " << what << "\n"; }

    // Decodes glTF image `image` into linear texels (sRGB-decoded for colour inputs), once per
    // image and colour space. An image without pixels (a format no decoder knows) is skipped
    // with a warning: the material renders without that texture.
    int texture_of(int image, bool srgb) {
        auto it = texture_of_image.find({image, srgb});
        if (it != texture_of_image.end()) return it->second;
        const tinygltf::Image& img = model.images[size_t(image)];
        const std::string where = "/images/" + std::to_string(image) + (img.uri.empty() ? "" : " ('" + img.uri + "')");
        int comps = img.component, bits = img.bits;
        size_t bytes_per = bits == 16 ? 2 : 1;
        if (img.width <= 0 || img.height <= 0 || img.image.empty() || comps < 1 || comps > 4 ||
            img.image.size() < size_t(img.width) * size_t(img.height) * size_t(comps) * bytes_per) {
            if (warned_images.insert(image).second)
                warn(where + (img.mimeType.empty() ? "" : " (" + img.mimeType + ")") +
                     ": no decoder gave its pixels; the materials using it render without this texture");
            texture_of_image[{image, srgb}] = -1;
            return -1;
        }
        // The loader checked each image's declared size; an image read as both sRGB and linear
        // data is two textures, and the total counts both.
        const std::string refused = reserve_texture_bytes(where, uint32_t(img.width), uint32_t(img.height), texture_limit, texture_bytes_used);
        if (!refused.empty()) fail(path, refused);
        float table[256];
        for (int v = 0; v < 256; ++v) table[v] = srgb ? srgb_to_linear(v / 255.0) : float(v) / 255.0f;
        std::vector<vec4> texels(size_t(img.width) * size_t(img.height));
        for (size_t i = 0; i < texels.size(); ++i) {
            float v[4] = {0, 0, 0, 1};
            for (int c = 0; c < comps; ++c) {
                size_t at = (i * size_t(comps) + size_t(c)) * bytes_per;
                if (bytes_per == 2) {
                    double x = double(img.image[at] | (img.image[at + 1] << 8)) / 65535.0;
                    v[c] = srgb ? srgb_to_linear(x) : float(x);
                } else {
                    v[c] = table[img.image[at]];
                }
                // Alpha is linear in every glTF image (section 3.9.2).
                if (c == 3 || (comps == 2 && c == 1))
                    v[c] = bytes_per == 2 ? float(double(img.image[at] | (img.image[at + 1] << 8)) / 65535.0) : float(img.image[at]) / 255.0f;
            }
            if (comps == 1) v[1] = v[2] = v[0];
            if (comps == 2) { v[3] = v[1]; v[1] = v[2] = v[0]; }
            texels[i] = vec4(v[0], v[1], v[2], v[3]);
        }
        scene.textures.push_back(make_texture(img.width, img.height, std::move(texels)));
        int id = int(scene.textures.size()) - 1;
        texture_of_image[{image, srgb}] = id;
        return id;
    }

    // A textureInfo: its texture's image and sampler, its uv set and KHR_texture_transform.
    TextureSlot slot(int texture, int texcoord, const tinygltf::ExtensionMap& extensions, bool srgb, const std::string& where) {
        TextureSlot s;
        if (texture < 0 || size_t(texture) >= model.textures.size()) return s;
        const tinygltf::Texture& gt = model.textures[size_t(texture)];
        if (gt.source < 0 || size_t(gt.source) >= model.images.size()) {
            warn(where + ": texture " + std::to_string(texture) + " has no image it can read (is it an extension's image?); ignored");
            return s;
        }
        if (gt.sampler >= 0 && size_t(gt.sampler) < model.samplers.size()) {
            const tinygltf::Sampler& gs = model.samplers[size_t(gt.sampler)];
            s.sampler.wrap_s = wrap_mode(gs.wrapS);
            s.sampler.wrap_t = wrap_mode(gs.wrapT);
            s.sampler.mag_linear = gs.magFilter != TINYGLTF_TEXTURE_FILTER_NEAREST;
            s.sampler.min = min_filter(gs.minFilter);
        }
        s.texcoord = texcoord;
        if (auto it = extensions.find("KHR_texture_transform"); it != extensions.end()) {
            const tinygltf::Value& t = it->second;
            if (t.Has("offset") && t.Get("offset").IsArray() && t.Get("offset").ArrayLen() == 2)
                s.transform.offset = vec2(float(number(t.Get("offset").Get(0), 0.0)), float(number(t.Get("offset").Get(1), 0.0)));
            if (t.Has("scale") && t.Get("scale").IsArray() && t.Get("scale").ArrayLen() == 2)
                s.transform.scale = vec2(float(number(t.Get("scale").Get(0), 1.0)), float(number(t.Get("scale").Get(1), 1.0)));
            if (t.Has("rotation")) s.transform.rotation = float(number(t.Get("rotation"), 0.0));
            if (t.Has("texCoord")) s.texcoord = int(number(t.Get("texCoord"), double(texcoord)));
        }
        if (s.texcoord != 0 && s.texcoord != 1) {
            warn(where + ": reads TEXCOORD_" + std::to_string(s.texcoord) + "; only TEXCOORD_0 and TEXCOORD_1 are read, so the texture is ignored");
            return TextureSlot{};
        }
        s.texture = texture_of(gt.source, srgb);
        return s;
    }

    void load() {
        for (size_t i = 0; i < model.materials.size(); ++i) {
            const tinygltf::Material& gm = model.materials[i];
            const auto& pbr = gm.pbrMetallicRoughness;
            const std::string where = "/materials/" + std::to_string(i);
            Material m;
            m.name = gm.name;
            m.metallic_roughness = true;
            vec4 base(1.0f);
            for (size_t c = 0; c < 4 && c < pbr.baseColorFactor.size(); ++c) base[int(c)] = float(pbr.baseColorFactor[c]);
            set_from_metallic_roughness(m, vec3(base), float(pbr.metallicFactor), float(pbr.roughnessFactor));
            m.opacity = base.w;
            m.base_color_texture = slot(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbr.baseColorTexture.extensions,
                                        true, where + "/pbrMetallicRoughness/baseColorTexture");
            m.metallic_roughness_texture =
                slot(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
                     pbr.metallicRoughnessTexture.extensions, false, where + "/pbrMetallicRoughness/metallicRoughnessTexture");
            m.normal_texture = slot(gm.normalTexture.index, gm.normalTexture.texCoord, gm.normalTexture.extensions, false,
                                    where + "/normalTexture");
            m.normal_scale = float(gm.normalTexture.scale);
            m.occlusion_texture = slot(gm.occlusionTexture.index, gm.occlusionTexture.texCoord, gm.occlusionTexture.extensions,
                                       false, where + "/occlusionTexture");
            m.occlusion_strength = float(gm.occlusionTexture.strength);
            m.emissive_texture = slot(gm.emissiveTexture.index, gm.emissiveTexture.texCoord, gm.emissiveTexture.extensions, true,
                                      where + "/emissiveTexture");
            float strength = 1.0f;
            for (const auto& [name, value] : gm.extensions) {
                if (name == "KHR_materials_emissive_strength") strength = float(number(value.Get("emissiveStrength"), 1.0));
                else if (name == "KHR_materials_unlit") m.unlit = true;
                else ignored_extensions[name].push_back(i);
            }
            for (size_t c = 0; c < 3 && c < gm.emissiveFactor.size(); ++c) m.emissive[int(c)] = float(gm.emissiveFactor[c]) * strength;
            if (!all_finite(m.emissive)) m.emissive = vec3(0.0f);
            // An emissive texture without a factor emits nothing (the factor defaults to 0).
            if (!m.emits()) m.emissive_texture = TextureSlot{};
            m.alpha_mode = gm.alphaMode == "MASK" ? AlphaMode::Mask : gm.alphaMode == "BLEND" ? AlphaMode::Blend : AlphaMode::Opaque;
            m.alpha_cutoff = float(gm.alphaCutoff);
            m.double_sided = gm.doubleSided;
            scene.materials.push_back(m);
        }
        // One warning per extension, naming it and the materials that use it.
        for (const auto& [name, materials] : ignored_extensions) {
            std::string list;
            for (size_t k = 0; k < materials.size() && k < 8; ++k) list += (k ? ", " : "") + std::to_string(materials[k]);
            if (materials.size() > 8) list += ", ...";
            warn("material extension " + name + " is not supported and is ignored (material" + (materials.size() > 1 ? "s " : " ") + list + ")");
        }
        // For primitives without a material. glTF's default (white, metallic 1, roughness 1) has no
        // diffuse term at all in Blinn-Phong, so it would render black; a plain grey diffuse says
        // "no material" more honestly.
        Material fallback;
        fallback.name = "default";
        set_from_metallic_roughness(fallback, vec3(0.8f), 0.0f, 1.0f);
        scene.materials.push_back(fallback);
    }
};
}  // namespace

void load_gltf_materials(const std::string& path, const tinygltf::Model& model, Scene& scene) {
    MaterialLoader loader{path, model, scene, {}, {}, scene_texture_limit(), 0, {}};
    loader.load();
}
}  // namespace obscura
