// Materials: textureInfo bindings, factors and the KHR_materials_* extensions.
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

// A textureInfo object: `index` into textures, `texCoord`, and KHR_texture_transform.
void Validator::check_texture_info(const json& o, const std::string& p, std::string_view key, TexKind kind, MaterialInfo& m) {
    const json* t = get_object(o, p, key, false);
    if (!t) return;
    const std::string tp = ptr(p, key);
    check_common(*t, tp, Loc::TextureInfo);
    resolve(get_index(*t, tp, "index", true), texture_count_, ptr(tp, "index"));
    int64_t tex_coord = get_uint(*t, tp, "texCoord", false, 0, 0);
    if (kind == TexKind::Normal) get_number(*t, tp, "scale", false, kAnyNumber);
    if (kind == TexKind::Occlusion) get_number(*t, tp, "strength", false, kUnitInterval);
    if (const json* tt = extension(*t, "KHR_texture_transform")) {
        const std::string xp = extension_ptr(tp, "KHR_texture_transform");
        check_common(*tt, xp, Loc::Other);
        get_numbers(*tt, xp, "offset", false, {2}, kAnyNumber);
        get_number(*tt, xp, "rotation", false, kAnyNumber);
        get_numbers(*tt, xp, "scale", false, {2}, kAnyNumber);
        const int64_t override_coord = get_uint(*tt, xp, "texCoord", false);
        if (override_coord >= 0) tex_coord = override_coord;
    }
    m.tex_coords.emplace_back(tp, tex_coord);
}

void Validator::check_materials() {
    materials_.resize(root_count("materials"));
    for_each_root_object("materials", [&](const json& o, const std::string& p, size_t i) {
        MaterialInfo& m = materials_[i];
        check_common(o, p, Loc::Material);
        if (const json* pbr = get_object(o, p, "pbrMetallicRoughness", false)) {
            const std::string pp = ptr(p, "pbrMetallicRoughness");
            check_common(*pbr, pp, Loc::Other);
            get_numbers(*pbr, pp, "baseColorFactor", false, {4}, kUnitInterval);
            check_texture_info(*pbr, pp, "baseColorTexture", TexKind::Plain, m);
            get_number(*pbr, pp, "metallicFactor", false, kUnitInterval);
            get_number(*pbr, pp, "roughnessFactor", false, kUnitInterval);
            check_texture_info(*pbr, pp, "metallicRoughnessTexture", TexKind::Plain, m);
        }
        check_texture_info(o, p, "normalTexture", TexKind::Normal, m);
        check_texture_info(o, p, "occlusionTexture", TexKind::Occlusion, m);
        check_texture_info(o, p, "emissiveTexture", TexKind::Plain, m);
        get_numbers(o, p, "emissiveFactor", false, {3}, kUnitInterval);
        get_string(o, p, "alphaMode", false);
        get_number(o, p, "alphaCutoff", false, kNonNegative);
        get_bool(o, p, "doubleSided");
        check_material_extensions(o, p, m);
    });
}

// The KHR_materials_* extensions: factor ranges and their texture bindings.
void Validator::check_material_extensions(const json& o, const std::string& p, MaterialInfo& m) {
    struct Factor { const char* key; Range range; size_t length; };  // length 0: scalar
    struct Spec { const char* name; std::vector<Factor> factors; std::vector<std::pair<const char*, TexKind>> textures; };
    static const std::vector<Spec> specs = {
        {"KHR_materials_anisotropy", {{"anisotropyStrength", kUnitInterval, 0}, {"anisotropyRotation", kAnyNumber, 0}},
         {{"anisotropyTexture", TexKind::Plain}}},
        {"KHR_materials_clearcoat", {{"clearcoatFactor", kUnitInterval, 0}, {"clearcoatRoughnessFactor", kUnitInterval, 0}},
         {{"clearcoatTexture", TexKind::Plain}, {"clearcoatRoughnessTexture", TexKind::Plain}, {"clearcoatNormalTexture", TexKind::Normal}}},
        {"KHR_materials_dispersion", {{"dispersion", kNonNegative, 0}}, {}},
        {"KHR_materials_emissive_strength", {{"emissiveStrength", kNonNegative, 0}}, {}},
        {"KHR_materials_iridescence",
         {{"iridescenceFactor", kUnitInterval, 0}, {"iridescenceIor", Range{1.0, std::numeric_limits<double>::infinity()}, 0},
          {"iridescenceThicknessMinimum", kNonNegative, 0}, {"iridescenceThicknessMaximum", kNonNegative, 0}},
         {{"iridescenceTexture", TexKind::Plain}, {"iridescenceThicknessTexture", TexKind::Plain}}},
        {"KHR_materials_pbrSpecularGlossiness",
         {{"diffuseFactor", kUnitInterval, 4}, {"specularFactor", kUnitInterval, 3}, {"glossinessFactor", kUnitInterval, 0}},
         {{"diffuseTexture", TexKind::Plain}, {"specularGlossinessTexture", TexKind::Plain}}},
        {"KHR_materials_sheen", {{"sheenColorFactor", kUnitInterval, 3}, {"sheenRoughnessFactor", kUnitInterval, 0}},
         {{"sheenColorTexture", TexKind::Plain}, {"sheenRoughnessTexture", TexKind::Plain}}},
        {"KHR_materials_specular", {{"specularFactor", kUnitInterval, 0}, {"specularColorFactor", kNonNegative, 3}},
         {{"specularTexture", TexKind::Plain}, {"specularColorTexture", TexKind::Plain}}},
        {"KHR_materials_transmission", {{"transmissionFactor", kUnitInterval, 0}}, {{"transmissionTexture", TexKind::Plain}}},
        {"KHR_materials_unlit", {}, {}},
        {"KHR_materials_volume",
         {{"thicknessFactor", kNonNegative, 0}, {"attenuationDistance", kPositive, 0}, {"attenuationColor", kUnitInterval, 3}},
         {{"thicknessTexture", TexKind::Plain}}},
    };
    for (const Spec& spec : specs) {
        const json* e = extension(o, spec.name);
        if (!e) continue;
        const std::string ep = extension_ptr(p, spec.name);
        check_common(*e, ep, Loc::Other);
        for (const Factor& f : spec.factors) {
            if (f.length == 0) get_number(*e, ep, f.key, false, f.range);
            else get_numbers(*e, ep, f.key, false, {f.length}, f.range);
        }
        for (const auto& [key, kind] : spec.textures) check_texture_info(*e, ep, key, kind, m);
    }
    // ior is 0 (a special "infinite" value) or at least 1.
    if (const json* e = extension(o, "KHR_materials_ior")) {
        const std::string ep = extension_ptr(p, "KHR_materials_ior");
        check_common(*e, ep, Loc::Other);
        if (const json* ior = member(*e, "ior")) {
            if (!ior->is_number()) type_mismatch(ptr(ep, "ior"), *ior, "number");
            else if (const double v = ior->get<double>(); !(v == 0.0 || v >= 1.0) || !std::isfinite(v)) out_of_range(ptr(ep, "ior"), number_text(v));
        }
    }
}

}  // namespace obscura::gltf_validation
