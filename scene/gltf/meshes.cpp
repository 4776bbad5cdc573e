// Meshes and primitives: attribute semantics and formats, indices, morph targets, variants.
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

Validator::SemanticName Validator::parse_semantic(const std::string& s, bool morph) {
    SemanticName r;
    if (!s.empty() && s[0] == '_') { r.custom = r.valid = true; r.base = s; return r; }
    if (s == "POSITION" || s == "NORMAL" || s == "TANGENT") { r.valid = true; r.base = s; return r; }
    const size_t us = s.find('_');
    if (us == std::string::npos) return r;
    r.base = s.substr(0, us);
    const std::string digits = s.substr(us + 1);
    const bool array_semantic = morph ? (r.base == "TEXCOORD" || r.base == "COLOR")
                                      : (r.base == "TEXCOORD" || r.base == "COLOR" || r.base == "JOINTS" || r.base == "WEIGHTS");
    if (!array_semantic || digits.empty() || digits.size() > 9 || (digits.size() > 1 && digits[0] == '0')) return r;
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return r;
    r.index = std::stoll(digits);
    r.valid = true;
    return r;
}

std::vector<AccessorFormat> Validator::attribute_formats(const std::string& base, bool morph) const {
    auto f = [](const char* type, int64_t ct, bool norm = false) { return AccessorFormat{type, ct, norm}; };
    std::vector<AccessorFormat> out;
    if (!morph) {
        if (base == "POSITION") out = {f("VEC3", kFloat)};
        else if (base == "NORMAL") out = {f("VEC3", kFloat)};
        else if (base == "TANGENT") out = {f("VEC4", kFloat)};
        else if (base == "TEXCOORD") out = {f("VEC2", kFloat), f("VEC2", kUnsignedByte, true), f("VEC2", kUnsignedShort, true)};
        else if (base == "COLOR")
            out = {f("VEC3", kFloat), f("VEC3", kUnsignedByte, true), f("VEC3", kUnsignedShort, true),
                   f("VEC4", kFloat), f("VEC4", kUnsignedByte, true), f("VEC4", kUnsignedShort, true)};
        else if (base == "JOINTS") out = {f("VEC4", kUnsignedByte), f("VEC4", kUnsignedShort)};
        else if (base == "WEIGHTS") out = {f("VEC4", kFloat), f("VEC4", kUnsignedByte, true), f("VEC4", kUnsignedShort, true)};
        if (quantization_) {
            if (base == "POSITION")
                for (int64_t ct : {kByte, kUnsignedByte, kShort, kUnsignedShort}) { out.push_back(f("VEC3", ct)); out.push_back(f("VEC3", ct, true)); }
            if (base == "NORMAL") { out.push_back(f("VEC3", kByte, true)); out.push_back(f("VEC3", kShort, true)); }
            if (base == "TANGENT") { out.push_back(f("VEC4", kByte, true)); out.push_back(f("VEC4", kShort, true)); }
            if (base == "TEXCOORD")
                for (auto x : {f("VEC2", kByte), f("VEC2", kByte, true), f("VEC2", kUnsignedByte), f("VEC2", kShort), f("VEC2", kShort, true), f("VEC2", kUnsignedShort)})
                    out.push_back(x);
        }
    } else {
        if (base == "POSITION" || base == "NORMAL" || base == "TANGENT") out = {f("VEC3", kFloat)};
        else if (base == "TEXCOORD")
            out = {f("VEC2", kFloat), f("VEC2", kByte, true), f("VEC2", kUnsignedByte, true), f("VEC2", kShort, true), f("VEC2", kUnsignedShort, true)};
        else if (base == "COLOR")
            for (const char* t : {"VEC3", "VEC4"}) {
                out.push_back(f(t, kFloat));
                for (int64_t ct : {kByte, kUnsignedByte, kShort, kUnsignedShort}) out.push_back(f(t, ct, true));
            }
        if (quantization_) {
            if (base == "POSITION") for (int64_t ct : {kByte, kShort}) { out.push_back(f("VEC3", ct)); out.push_back(f("VEC3", ct, true)); }
            if (base == "NORMAL" || base == "TANGENT") { out.push_back(f("VEC3", kByte, true)); out.push_back(f("VEC3", kShort, true)); }
            if (base == "TEXCOORD") { out.push_back(f("VEC2", kByte)); out.push_back(f("VEC2", kShort)); }
        }
    }
    return out;
}

void Validator::check_meshes() {
    meshes_.resize(root_count("meshes"));
    for_each_root_object("meshes", [&](const json& o, const std::string& p, size_t i) {
        check_common(o, p, Loc::Mesh);
        MeshInfo& mesh = meshes_[i];
        bool weights_present = false;
        const std::vector<double> weights = get_numbers(o, p, "weights", false, {}, kAnyNumber, &weights_present);
        const json* prims = get_array(o, p, "primitives", true);
        if (!prims) return;
        const std::string pp = ptr(p, "primitives");
        int64_t first_targets = -1;
        for (size_t k = 0; k < prims->size(); ++k) {
            const std::string kp = ptr(pp, k);
            if (!(*prims)[k].is_object()) {
                error("ARRAY_TYPE_MISMATCH", kp, "Type mismatch. Array element " + describe((*prims)[k]) + " is not a 'object'.");
                continue;
            }
            const int64_t targets = check_primitive((*prims)[k], kp, mesh);
            if (k == 0) first_targets = targets;
            else if (targets != first_targets)
                error("MESH_PRIMITIVES_UNEQUAL_TARGETS_COUNT", targets > 0 ? ptr(kp, "targets") : kp, "All primitives must have the same number of morph targets.");
        }
        mesh.target_count = std::max<int64_t>(first_targets, 0);
        if (weights_present && int64_t(weights.size()) != mesh.target_count)
            error("MESH_INVALID_WEIGHTS_COUNT", ptr(p, "weights"), "The length of weights array (" + std::to_string(weights.size()) +
                  ") does not match the number of morph targets (" + std::to_string(mesh.target_count) + ").");
    });
}

// Checks one mesh primitive; returns its number of morph targets.
int64_t Validator::check_primitive(const json& o, const std::string& p, MeshInfo& mesh) {
    check_common(o, p, Loc::MeshPrimitive);
    const int64_t mode = get_int(o, p, "mode", false, 0, 6, 4);
    const json* attributes = get_object(o, p, "attributes", true);
    const std::string ap = ptr(p, "attributes");
    std::map<std::string, int64_t> attribute_accessors;  // semantic -> accessor index
    int64_t vertex_count = -1;
    int64_t texcoord_sets = 0;
    if (attributes) {
        if (attributes->empty()) error("EMPTY_ENTITY", ap, "Entity cannot be empty.");
        std::map<std::string, std::pair<int64_t, int64_t>> sets;  // base -> (count, max index)
        for (const auto& [semantic, value] : attributes->items()) {
            const SemanticName name = parse_semantic(semantic, false);
            if (!name.valid) error("MESH_PRIMITIVE_INVALID_ATTRIBUTE", ptr(ap, semantic), "Invalid attribute name.");
            else if (name.index >= 0) { auto& s = sets[name.base]; ++s.first; s.second = std::max(s.second, name.index); }
            if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<int64_t>() < 0)) {
                error("INVALID_INDEX", ptr(ap, semantic), "Index must be a non-negative integer.");
                continue;
            }
            attribute_accessors[semantic] = int64_t(std::min<uint64_t>(value.get<uint64_t>(), uint64_t(std::numeric_limits<int64_t>::max())));
        }
        int64_t joints = 0, weights = 0;
        for (const char* base : {"COLOR", "JOINTS", "TEXCOORD", "WEIGHTS"}) {
            const auto it = sets.find(base);
            if (it == sets.end()) continue;
            const auto [count, max_index] = it->second;
            int64_t usable = count;
            if (max_index + 1 != count) {
                error("MESH_PRIMITIVE_INDEXED_SEMANTIC_CONTINUITY", ap, std::string("Indices for indexed attribute semantic '") + base +
                      "' must start with 0 and be continuous. Total expected indices: " + std::to_string(max_index + 1) +
                      ", total provided indices: " + std::to_string(count) + ".");
                usable = 0;
            }
            if (std::string_view(base) == "JOINTS") joints = usable;
            if (std::string_view(base) == "WEIGHTS") weights = usable;
            if (std::string_view(base) == "TEXCOORD") texcoord_sets = usable;
        }
        if (joints != weights)
            error("MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH", ap, "Number of JOINTS attribute semantics (" + std::to_string(joints) +
                  ") does not match the number of WEIGHTS (" + std::to_string(weights) + ").");
        else if (joints > 0)
            mesh.skinned = true;
        for (const auto& [semantic, index] : attribute_accessors)
            link_attribute(semantic, index, ptr(ap, semantic), false, vertex_count, nullptr, joints == weights);
    }

    const int64_t indices = get_index(o, p, "indices", false);
    if (resolve(indices, accessors_.size(), ptr(p, "indices"))) link_indices(indices, ptr(p, "indices"), vertex_count);

    const int64_t material = get_index(o, p, "material", false);
    if (resolve(material, materials_.size(), ptr(p, "material"))) {
        for (const auto& [binding, tex_coord] : materials_[size_t(material)].tex_coords)
            if (tex_coord + 1 > texcoord_sets)
                error("MESH_PRIMITIVE_TOO_FEW_TEXCOORDS", ptr(p, "material"), "Material is incompatible with mesh primitive: Texture binding '" +
                      binding + "' needs 'TEXCOORD_" + std::to_string(tex_coord) + "' attribute.");
    }
    (void)mode;

    int64_t target_count = 0;
    if (const json* targets = get_array(o, p, "targets", false)) {
        target_count = int64_t(targets->size());
        const std::string tp = ptr(p, "targets");
        // Like Khronos, a malformed targets list counts as none for the per-mesh comparisons.
        for (const json& target : *targets)
            if (!target.is_object() || target.empty()) target_count = 0;
        for (size_t t = 0; t < targets->size(); ++t) {
            const json& target = (*targets)[t];
            const std::string tip = ptr(tp, t);
            if (!target.is_object()) {
                error("ARRAY_TYPE_MISMATCH", tp, "Type mismatch. Array element " + describe(target) + " is not a 'object'.");
                continue;
            }
            if (target.empty()) error("EMPTY_ENTITY", tip, "Entity cannot be empty.");
            for (const auto& [semantic, value] : target.items()) {
                const std::string sp = ptr(tip, semantic);
                if (!parse_semantic(semantic, true).valid) error("MESH_PRIMITIVE_INVALID_ATTRIBUTE", sp, "Invalid attribute name.");
                if (!value.is_number_integer() || (!value.is_number_unsigned() && value.get<int64_t>() < 0)) {
                    error("INVALID_INDEX", sp, "Index must be a non-negative integer.");
                    continue;
                }
                const int64_t index = int64_t(std::min<uint64_t>(value.get<uint64_t>(), uint64_t(std::numeric_limits<int64_t>::max())));
                const auto base = attribute_accessors.find(semantic);
                int64_t base_count = -1;
                if (base == attribute_accessors.end()) {
                    error("MESH_PRIMITIVE_MORPH_TARGET_NO_BASE_ACCESSOR", sp, "The mesh primitive does not define this attribute semantic.");
                } else if (const AccessorInfo* b = accessor_at(base->second)) {
                    base_count = b->count;
                }
                link_attribute(semantic, index, sp, true, vertex_count, &base_count, true);
            }
        }
    }
    if (const json* variants = extension(o, "KHR_materials_variants")) check_primitive_variants(*variants, extension_ptr(p, "KHR_materials_variants"));
    return target_count;
}

// A vertex attribute (or morph target attribute) accessor: format, bounds, layout.
void Validator::link_attribute(const std::string& semantic, int64_t index, const std::string& sp, bool morph, int64_t& vertex_count,
                               const int64_t* base_count, bool register_checks) {
    if (!resolve(index, accessors_.size(), sp)) return;
    const AccessorInfo& a = accessors_[size_t(index)];
    set_view_usage(a.buffer_view, ViewUsage::Vertex, sp);
    const SemanticName name = parse_semantic(semantic, morph);
    if (semantic == "POSITION" && (!a.has_min || !a.has_max))
        error("MESH_PRIMITIVE_POSITION_ACCESSOR_WITHOUT_BOUNDS", sp, "accessor.min and accessor.max must be defined for POSITION attribute accessor.");
    const std::vector<AccessorFormat> formats = name.valid && !name.custom ? attribute_formats(name.base, morph) : std::vector<AccessorFormat>{};
    bool format_ok = true;
    if (!formats.empty()) {
        if (a.component_type >= 0 && a.components > 0 && std::find(formats.begin(), formats.end(), a.format()) == formats.end()) {
            error("MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_INVALID_FORMAT", sp, "Invalid accessor format '" + format_name(a.format()) + "' for this attribute semantic.");
            format_ok = false;
        }
    } else if (a.component_type == kUnsignedInt) {
        error("MESH_PRIMITIVE_ATTRIBUTES_ACCESSOR_UNSIGNED_INT", sp, "Mesh attributes cannot use UNSIGNED_INT component type.");
    }
    const BufferViewInfo* v = view_of(a);
    if (a.byte_offset % 4 != 0 || (a.element_length % 4 != 0 && v && v->byte_stride < 0))
        error("MESH_PRIMITIVE_ACCESSOR_UNALIGNED", sp, "Vertex attribute data must be aligned to 4-byte boundaries.");
    if (morph) {
        if (base_count && *base_count >= 0 && a.count >= 0 && *base_count != a.count)
            error("MESH_PRIMITIVE_MORPH_TARGET_INVALID_ATTRIBUTE_COUNT", sp, "Base accessor has different count.");
    } else if (a.count >= 0) {
        if (vertex_count < 0) vertex_count = a.count;
        else if (vertex_count != a.count)
            error("MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT", sp, "All accessors of the same primitive must have the same count.");
    }
    // Interleaving needs an explicit stride: without one, two accessors in one view would overlap.
    if (v && v->byte_stride < 0) {
        BufferViewInfo& mv = views_[size_t(a.buffer_view)];
        if (mv.strideless_vertex_accessors.insert(size_t(index)).second && mv.strideless_vertex_accessors.size() > 1)
            error("MESH_PRIMITIVE_ACCESSOR_WITHOUT_BYTESTRIDE", sp, "bufferView.byteStride must be defined when two or more accessors use the same buffer view.");
    }
    if (morph || !format_ok || !register_checks) return;
    if (semantic == "NORMAL") register_check(size_t(index), DataCheck::UnitNormal, sp);
    else if (semantic == "TANGENT") register_check(size_t(index), DataCheck::UnitTangent, sp);
    else if (semantic == "COLOR_0" && a.component_type == kFloat) register_check(size_t(index), DataCheck::ClampedColor, sp);
    else if (name.base == "WEIGHTS" && semantic == "WEIGHTS_0") register_check(size_t(index), DataCheck::Weights, sp);
}

void Validator::link_indices(int64_t index, const std::string& ip, int64_t vertex_count) {
    const AccessorInfo& a = accessors_[size_t(index)];
    set_view_usage(a.buffer_view, ViewUsage::Index, ip);
    if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
        error("MESH_PRIMITIVE_INDICES_ACCESSOR_WITH_BYTESTRIDE", ip, "bufferView.byteStride must not be defined for indices accessor.");
    const bool format_ok = a.type == "SCALAR" && !a.normalized &&
                           (a.component_type == kUnsignedByte || a.component_type == kUnsignedShort || a.component_type == kUnsignedInt);
    if (!format_ok) {
        if (a.component_type >= 0 && a.components > 0)
            error("MESH_PRIMITIVE_INDICES_ACCESSOR_INVALID_FORMAT", ip, "Invalid indices accessor format '" + format_name(a.format()) +
                  "'. Must be one of ('{SCALAR, UNSIGNED_BYTE}', '{SCALAR, UNSIGNED_SHORT}', '{SCALAR, UNSIGNED_INT}').");
        return;
    }
    RegisteredCheck c{size_t(index), DataCheck::Indices, ip};
    c.max_vertex_index = vertex_count >= 0 ? vertex_count - 1 : -1;
    checks_.push_back(std::move(c));
}

void Validator::check_primitive_variants(const json& e, const std::string& ep) {
    check_common(e, ep, Loc::Other);
    const json* mappings = get_array(e, ep, "mappings", true);
    if (!mappings) return;
    const std::string mp = ptr(ep, "mappings");
    std::set<int64_t> used_variants;
    for (size_t i = 0; i < mappings->size(); ++i) {
        const json& m = (*mappings)[i];
        const std::string ip = ptr(mp, i);
        if (!m.is_object()) { type_mismatch(ip, m, "object"); continue; }
        check_common(m, ip, Loc::Other);
        if (!have_variants_ext_)
            error("UNSATISFIED_DEPENDENCY", ip, "Dependency failed. '/extensions/KHR_materials_variants' must be defined.");
        const std::vector<int64_t> variants = get_indices(m, ip, "variants", true);
        for (size_t k = 0; k < variants.size(); ++k) {
            if (variants[k] < 0) continue;
            const std::string vp = ptr(ptr(ip, "variants"), k);
            if (have_variants_ext_) resolve(variants[k], variant_count_, vp);
            if (!used_variants.insert(variants[k]).second)
                error("KHR_MATERIALS_VARIANTS_NON_UNIQUE_VARIANT", vp, "This variant is used more than once for this mesh primitive.");
        }
        resolve(get_index(m, ip, "material", true), materials_.size(), ptr(ip, "material"));
    }
}

void Validator::register_check(size_t accessor, DataCheck kind, const std::string& p, bool cubic) {
    RegisteredCheck c{accessor, kind, p};
    c.cubic = cubic;
    checks_.push_back(std::move(c));
}

}  // namespace obscura::gltf_validation
