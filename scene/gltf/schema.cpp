// JSON pointers and value descriptions, issue reporting, typed member access (each reports the
// Khronos schema error for a bad value), and where each known extension's objects may appear.
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

namespace {

std::string escape_token(std::string_view token) {
    std::string out;
    out.reserve(token.size());
    for (char c : token) {
        if (c == '~') out += "~0";
        else if (c == '/') out += "~1";
        else out += c;
    }
    return out;
}

struct KnownExtension {
    const char* name;
    std::vector<Loc> locations;  // empty: the extension defines no objects at all
};

const std::vector<KnownExtension>& known_extensions() {
    static const std::vector<KnownExtension> table = {
        {"CESIUM_RTC", {Loc::Root}},
        {"EXT_texture_webp", {Loc::Texture}},
        {"KHR_texture_basisu", {Loc::Texture}},
        {"KHR_animation_pointer", {Loc::AnimationChannelTarget}},
        {"KHR_lights_punctual", {Loc::Root, Loc::Node}},
        {"KHR_materials_anisotropy", {Loc::Material}},
        {"KHR_materials_clearcoat", {Loc::Material}},
        {"KHR_materials_dispersion", {Loc::Material}},
        {"KHR_materials_emissive_strength", {Loc::Material}},
        {"KHR_materials_ior", {Loc::Material}},
        {"KHR_materials_iridescence", {Loc::Material}},
        {"KHR_materials_pbrSpecularGlossiness", {Loc::Material}},
        {"KHR_materials_sheen", {Loc::Material}},
        {"KHR_materials_specular", {Loc::Material}},
        {"KHR_materials_transmission", {Loc::Material}},
        {"KHR_materials_unlit", {Loc::Material}},
        {"KHR_materials_variants", {Loc::Root, Loc::MeshPrimitive}},
        {"KHR_materials_volume", {Loc::Material}},
        {"KHR_mesh_quantization", {}},
        {"KHR_node_visibility", {Loc::Node}},
        {"KHR_texture_transform", {Loc::TextureInfo}},
    };
    return table;
}

const KnownExtension* find_known_extension(std::string_view name) {
    for (const KnownExtension& e : known_extensions())
        if (name == e.name) return &e;
    return nullptr;
}

}  // namespace

std::string ptr(const std::string& base, std::string_view key) { return base + "/" + escape_token(key); }
std::string ptr(const std::string& base, size_t index) { return base + "/" + std::to_string(index); }
// The pointer of an object itself; the root is "/" in the Khronos reports.
std::string object_ptr(const std::string& p) { return p.empty() ? "/" : p; }

std::string describe(const json& v) {
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 48) s = s.substr(0, 45) + "...";
    return s;
}

std::string number_text(double v) {
    if (std::isnan(v)) return "NaN";
    if (std::isinf(v)) return v > 0 ? "Infinity" : "-Infinity";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}

void Validator::error(std::string code, std::string pointer, std::string message) {
    if (issues_.size() >= kMaxIssues) return;
    issues_.push_back({std::move(code), std::move(pointer), std::move(message)});
}

void Validator::undefined(const std::string& p, std::string_view key) {
    error("UNDEFINED_PROPERTY", object_ptr(p), "Property '" + std::string(key) + "' must be defined.");
}

void Validator::type_mismatch(const std::string& p, const json& v, const char* expected) {
    error("TYPE_MISMATCH", p, "Type mismatch. Property value " + describe(v) + " is not a '" + expected + "'.");
}

void Validator::out_of_range(const std::string& p, const std::string& value) {
    error("VALUE_NOT_IN_RANGE", p, "Value " + value + " is out of range.");
}

void Validator::unresolved(const std::string& p, int64_t index) {
    error("UNRESOLVED_REFERENCE", p, "Unresolved reference: " + std::to_string(index) + ".");
}

const json* Validator::member(const json& o, std::string_view key) {
    if (!o.is_object()) return nullptr;
    const auto it = o.find(key);
    return it == o.end() ? nullptr : &*it;
}

const json* Validator::get_object(const json& o, const std::string& p, std::string_view key, bool required) {
    const json* v = member(o, key);
    if (!v) {
        if (required) undefined(p, key);
        return nullptr;
    }
    if (!v->is_object()) {
        type_mismatch(ptr(p, key), *v, "object");
        return nullptr;
    }
    return v;
}

// A non-empty array, or nullptr (after reporting) if absent, of the wrong type or empty.
const json* Validator::get_array(const json& o, const std::string& p, std::string_view key, bool required) {
    const json* v = member(o, key);
    if (!v) {
        if (required) undefined(p, key);
        return nullptr;
    }
    if (!v->is_array()) {
        type_mismatch(ptr(p, key), *v, "array");
        return nullptr;
    }
    if (v->empty()) {
        error("EMPTY_ENTITY", ptr(p, key), "Entity cannot be empty.");
        return nullptr;
    }
    return v;
}

const std::string* Validator::get_string(const json& o, const std::string& p, std::string_view key, bool required) {
    const json* v = member(o, key);
    if (!v) {
        if (required) undefined(p, key);
        return nullptr;
    }
    if (!v->is_string()) {
        type_mismatch(ptr(p, key), *v, "string");
        return nullptr;
    }
    return v->get_ptr<const std::string*>();
}

std::optional<bool> Validator::get_bool(const json& o, const std::string& p, std::string_view key) {
    const json* v = member(o, key);
    if (!v) return std::nullopt;
    if (!v->is_boolean()) {
        type_mismatch(ptr(p, key), *v, "boolean");
        return std::nullopt;
    }
    return v->get<bool>();
}

// An integer in [min, max]; `absent` when missing or invalid.
int64_t Validator::get_int(const json& o, const std::string& p, std::string_view key, bool required, int64_t min, int64_t max,
                           int64_t absent) {
    const json* v = member(o, key);
    if (!v) {
        if (required) undefined(p, key);
        return absent;
    }
    if (!v->is_number_integer()) {
        type_mismatch(ptr(p, key), *v, "integer");
        return absent;
    }
    int64_t value;
    if (v->is_number_unsigned()) {
        const uint64_t u = v->get<uint64_t>();
        value = u > uint64_t(std::numeric_limits<int64_t>::max()) ? std::numeric_limits<int64_t>::max() : int64_t(u);
    } else {
        value = v->get<int64_t>();
    }
    if (value < min || value > max) {
        out_of_range(ptr(p, key), std::to_string(value));
        return absent;
    }
    return value;
}

int64_t Validator::get_uint(const json& o, const std::string& p, std::string_view key, bool required, int64_t min,
                            int64_t absent) {
    return get_int(o, p, key, required, min, std::numeric_limits<int64_t>::max(), absent);
}

int64_t Validator::get_index(const json& o, const std::string& p, std::string_view key, bool required) {
    return get_int(o, p, key, required, 0, std::numeric_limits<int64_t>::max(), -1);
}

std::optional<double> Validator::get_number(const json& o, const std::string& p, std::string_view key, bool required,
                                            const Range& range) {
    const json* v = member(o, key);
    if (!v) {
        if (required) undefined(p, key);
        return std::nullopt;
    }
    if (!v->is_number()) {
        type_mismatch(ptr(p, key), *v, "number");
        return std::nullopt;
    }
    const double value = v->get<double>();
    if (!range.contains(value)) {
        out_of_range(ptr(p, key), number_text(value));
        return std::nullopt;
    }
    return value;
}

// An array of numbers with one of the allowed lengths (any when `lengths` is empty); elements
// outside `range` are reported. `ok` is false if anything was wrong.
std::vector<double> Validator::get_numbers(const json& o, const std::string& p, std::string_view key, bool required,
                                           std::initializer_list<size_t> lengths, const Range& range, bool* present,
                                           bool* ok) {
    std::vector<double> out;
    if (present) *present = false;
    if (ok) *ok = false;
    const json* v = get_array(o, p, key, required);
    if (!v) return out;
    if (present) *present = true;
    const std::string ap = ptr(p, key);
    bool good = true;
    if (lengths.size() > 0 && std::find(lengths.begin(), lengths.end(), v->size()) == lengths.end()) {
        error("ARRAY_LENGTH_NOT_IN_LIST", ap, "Invalid array length " + std::to_string(v->size()) + ".");
        good = false;
    }
    for (size_t i = 0; i < v->size(); ++i) {
        const json& e = (*v)[i];
        if (!e.is_number()) {
            error("ARRAY_TYPE_MISMATCH", ptr(ap, i), "Type mismatch. Array element " + describe(e) + " is not a 'number'.");
            good = false;
            continue;
        }
        const double d = e.get<double>();
        if (!range.contains(d)) {
            out_of_range(ptr(ap, i), number_text(d));
            good = false;
        }
        out.push_back(d);
    }
    if (ok) *ok = good;
    return out;
}

// A non-empty array of unique non-negative integers (node children, scene nodes, skin joints).
std::vector<int64_t> Validator::get_indices(const json& o, const std::string& p, std::string_view key, bool required) {
    std::vector<int64_t> out;
    const json* v = get_array(o, p, key, required);
    if (!v) return out;
    const std::string ap = ptr(p, key);
    std::set<int64_t> seen;
    for (size_t i = 0; i < v->size(); ++i) {
        const json& e = (*v)[i];
        if (!e.is_number_integer() || (!e.is_number_unsigned() && e.get<int64_t>() < 0)) {
            error("INVALID_INDEX", ptr(ap, i), "Index must be a non-negative integer.");
            out.push_back(-1);
            continue;
        }
        const uint64_t u = e.get<uint64_t>();
        const int64_t index = u > uint64_t(std::numeric_limits<int64_t>::max()) ? std::numeric_limits<int64_t>::max() : int64_t(u);
        if (!seen.insert(index).second) error("DUPLICATE_ELEMENTS", ptr(ap, i), "Duplicate element.");
        out.push_back(index);
    }
    return out;
}

// Reports an out-of-range index; true when `index` refers to an existing object.
bool Validator::resolve(int64_t index, size_t count, const std::string& p) {
    if (index < 0) return false;
    if (uint64_t(index) >= count) {
        unresolved(p, index);
        return false;
    }
    return true;
}

size_t Validator::root_count(std::string_view key) const {
    const json* v = member(root_, key);
    return v && v->is_array() ? v->size() : 0;
}

// name, extensions (declared, allowed here, objects) and extras, common to all glTF objects.
void Validator::check_common(const json& o, const std::string& p, Loc loc) {
    get_string(o, p, "name", false);
    const json* ext = get_object(o, p, "extensions", false);
    if (!ext) return;
    const std::string ep = ptr(p, "extensions");
    for (const auto& [name, value] : ext->items()) {
        const std::string xp = ptr(ep, name);
        if (!extensions_used_.count(name)) error("UNDECLARED_EXTENSION", xp, "Extension is not declared in extensionsUsed.");
        if (const KnownExtension* known = find_known_extension(name)) {
            if (std::find(known->locations.begin(), known->locations.end(), loc) == known->locations.end())
                error("UNEXPECTED_EXTENSION_OBJECT", xp, "Unexpected location for this extension.");
        }
        if (!value.is_object()) type_mismatch(xp, value, "object");
    }
}

// The object of extension `name` on `o` if present and an object, with its pointer.
const json* Validator::extension(const json& o, std::string_view name) {
    const json* ext = member(o, "extensions");
    if (!ext || !ext->is_object()) return nullptr;
    const json* e = member(*ext, name);
    return e && e->is_object() ? e : nullptr;
}

std::string Validator::extension_ptr(const std::string& p, std::string_view name) { return ptr(ptr(p, "extensions"), name); }

}  // namespace obscura::gltf_validation
