// The validator's entry points: the scene file, the GLB container and its JSON, the document walk
// (asset, extension declarations, root-level extensions) and the public API.
#include "scene/gltf/validator.h"

#include "scene/glb.h"

namespace obscura::gltf_validation {

namespace {

bool ends_with_ci(std::string_view s, std::string_view suffix) {
    if (s.size() < suffix.size()) return false;
    for (size_t i = 0; i < suffix.size(); ++i)
        if (std::tolower((unsigned char)s[s.size() - suffix.size() + i]) != std::tolower((unsigned char)suffix[i]))
            return false;
    return true;
}

std::string hex32(uint32_t v) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%08x", v);
    return buf;
}

// Rejects JSON nested deeper than kMaxJsonDepth without parsing it (strings are skipped).
bool json_depth_ok(const uint8_t* data, size_t size) {
    int depth = 0;
    bool in_string = false, escaped = false;
    for (size_t i = 0; i < size; ++i) {
        const uint8_t c = data[i];
        if (in_string) {
            if (escaped) escaped = false;
            else if (c == '\\') escaped = true;
            else if (c == '"') in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > kMaxJsonDepth) return false;
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return true;
}

}  // namespace

std::vector<GltfIssue> Validator::run() {
    std::vector<uint8_t> bytes;
    const FileRead read = read_regular_file(path_, kMaxSceneFileBytes, kMaxSceneFileBytes, bytes);
    if (!read.ok && read.file_size > kMaxSceneFileBytes) {
        error("IO_ERROR", "", "The file is " + std::to_string(read.file_size) + " bytes, more than the 2 GiB a scene file may have.");
        return std::move(issues_);
    }
    if (!read.ok) {
        error("IO_ERROR", "", "Cannot read the file: it " + read.why + ".");
        return std::move(issues_);
    }
    const bool glb_magic = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    is_glb_ = glb_magic || ends_with_ci(path_, ".glb");
    const bool have_json = is_glb_ ? read_glb(bytes) : parse_json(bytes.data(), bytes.size());
    if (have_json) validate_document();
    return std::move(issues_);
}

bool Validator::parse_json(const uint8_t* data, size_t size) {
    if (size >= 3 && data[0] == 0xEF && data[1] == 0xBB && data[2] == 0xBF) {
        error("INVALID_JSON", "", "Invalid JSON data. Parser output: BOM found at the beginning of UTF-8 stream.");
        return false;
    }
    if (!json_depth_ok(data, size)) {
        error("INVALID_JSON", "", "Invalid JSON data. Parser output: nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels.");
        return false;
    }
    try {
        root_ = json::parse(data, data + size);
        // The schema's "integer" is a number without a fractional part: 1.0 is one (the
        // Khronos validator reports only a non-zero fraction, INTEGER_WRITTEN_AS_FLOAT).
        integral_numbers_to_integers(root_);
    } catch (const json::out_of_range& e) {
        // nlohmann refuses numbers beyond double range (e.g. 1e309), which glTF reads as infinity.
        error("VALUE_NOT_IN_RANGE", "", std::string("Number out of range. Parser output: ") + e.what());
        return false;
    } catch (const std::exception& e) {
        error("INVALID_JSON", "", std::string("Invalid JSON data. Parser output: ") + e.what());
        return false;
    }
    return true;
}

// GLB: 12-byte header, then 8-byte chunk headers each followed by its data; the first chunk is
// JSON, an optional BIN chunk carries buffer 0.
bool Validator::read_glb(const std::vector<uint8_t>& b) {
    const size_t size = b.size();
    if (size < 12) {
        error("GLB_UNEXPECTED_END_OF_HEADER", "", "Unexpected end of header.");
        return false;
    }
    const uint32_t magic = read_u32le(b.data()), version = read_u32le(b.data() + 4), length = read_u32le(b.data() + 8);
    if (magic != kGlbMagic) {
        error("GLB_INVALID_MAGIC", "", "Invalid GLB magic value (" + hex32(magic) + ").");
        return false;
    }
    if (version != 2) {
        error("GLB_UNKNOWN_VERSION", "", "Unknown GLB container version (" + std::to_string(version) + ").");
        return false;
    }
    const auto length_mismatch = [&] {
        error("GLB_LENGTH_MISMATCH", "", "Declared length (" + std::to_string(length) + ") does not match GLB length (" + std::to_string(size) + ").");
    };
    if (length <= 12) {
        error("GLB_LENGTH_TOO_SMALL", "", "Declared GLB length (" + std::to_string(length) + ") is too small.");
        if (length != size) length_mismatch();
        return false;
    }
    // A file shorter than declared is reported by the chunk that runs past its end. Bytes after
    // the declared length are not part of the GLB (a container may be followed by other data):
    // the loader ignores them with a warning.

    size_t offset = kGlbHeaderBytes;
    bool have_json = false, have_bin = false, json_ok = false;
    std::vector<uint8_t> json_bytes;
    int chunk_index = 0;
    while (true) {
        GlbChunk chunk;
        const GlbChunkRead read = read_glb_chunk(b.data(), size, length, offset, chunk);
        if (read == GlbChunkRead::End) break;
        if (read == GlbChunkRead::HeaderCut) {
            error("GLB_UNEXPECTED_END_OF_CHUNK_HEADER", "", "Unexpected end of chunk header.");
            return false;
        }
        const uint32_t chunk_length = chunk.length, chunk_type = chunk.type;
        if (chunk_length % 4 != 0)
            error("GLB_CHUNK_LENGTH_UNALIGNED", "", "Length of " + hex32(chunk_type) + " chunk is not aligned to 4-byte boundaries.");
        if (read == GlbChunkRead::PastDeclaredLength) {
            error("GLB_CHUNK_TOO_BIG", "", "Chunk (" + hex32(chunk_type) + ") length (" + std::to_string(chunk_length) + ") does not fit total GLB length.");
            return false;
        }
        if (read == GlbChunkRead::PastFileEnd) {
            error("GLB_UNEXPECTED_END_OF_CHUNK_DATA", "", "Unexpected end of chunk data.");
            return false;
        }
        const uint8_t* data = b.data() + chunk.offset;
        if (chunk_index == 0 && chunk_type != kGlbJsonChunk)
            error("GLB_UNEXPECTED_FIRST_CHUNK", "", "First chunk must be of JSON type. Found " + hex32(chunk_type) + " instead.");
        if (chunk_type == kGlbJsonChunk) {
            if (have_json) {
                error("GLB_DUPLICATE_CHUNK", "", "Chunk of type " + hex32(chunk_type) + " has already been used.");
            } else {
                have_json = true;
                if (chunk_length == 0) error("GLB_EMPTY_CHUNK", "", "Chunk (" + hex32(chunk_type) + ") cannot have zero length.");
                else if (chunk_index == 0) { json_bytes.assign(data, data + chunk_length); json_ok = true; }
            }
        } else if (chunk_type == kGlbBinChunk) {
            if (have_bin) {
                error("GLB_DUPLICATE_CHUNK", "", "Chunk of type " + hex32(chunk_type) + " has already been used.");
            } else {
                have_bin = true;
                bin_.assign(data, data + chunk_length);
                has_bin_ = true;
            }
        }
        offset = chunk.offset + chunk_length;
        ++chunk_index;
    }
    if (size < length) length_mismatch();
    if (!have_json) {
        error("GLB_MISSING_JSON_CHUNK", "", "The GLB container has no JSON chunk.");
        return false;
    }
    if (!json_ok) return false;
    // JSON chunk padding is trailing spaces, which the JSON grammar allows.
    return parse_json(json_bytes.data(), json_bytes.size());
}

void Validator::validate_document() {
    if (!root_.is_object()) {
        error("TYPE_MISMATCH", "", "Type mismatch. Property value " + describe(root_) + " is not a 'object'.");
        return;
    }
    check_extension_lists();
    check_common(root_, "", Loc::Root);
    check_asset();
    check_root_extensions();
    check_buffers();
    check_buffer_views();
    check_accessors();
    check_images();
    check_samplers();
    check_textures();
    check_materials();
    check_meshes();
    check_nodes();
    check_skins();
    check_cameras();
    check_animations();
    check_scenes();
    check_node_hierarchy();
    check_accessor_data();
}

void Validator::check_extension_lists() {
    if (const json* used = get_array(root_, "", "extensionsUsed", false)) {
        for (size_t i = 0; i < used->size(); ++i) {
            const json& e = (*used)[i];
            if (!e.is_string()) {
                error("ARRAY_TYPE_MISMATCH", ptr("/extensionsUsed", i), "Type mismatch. Array element " + describe(e) + " is not a 'string'.");
                continue;
            }
            if (!extensions_used_.insert(e.get<std::string>()).second)
                error("DUPLICATE_ELEMENTS", ptr("/extensionsUsed", i), "Duplicate element.");
        }
    }
    std::set<std::string> required;
    if (const json* req = get_array(root_, "", "extensionsRequired", false)) {
        for (size_t i = 0; i < req->size(); ++i) {
            const json& e = (*req)[i];
            if (!e.is_string()) {
                error("ARRAY_TYPE_MISMATCH", ptr("/extensionsRequired", i), "Type mismatch. Array element " + describe(e) + " is not a 'string'.");
                continue;
            }
            const std::string name = e.get<std::string>();
            if (!required.insert(name).second) error("DUPLICATE_ELEMENTS", ptr("/extensionsRequired", i), "Duplicate element.");
            if (!extensions_used_.count(name))
                error("UNUSED_EXTENSION_REQUIRED", ptr("/extensionsRequired", i), "Unused extension '" + name + "' cannot be required.");
        }
    }
    // KHR_mesh_quantization changes how attributes are read: a loader that ignores it would
    // misinterpret the data, so the extension must be required.
    if (const json* used = member(root_, "extensionsUsed"); used && used->is_array()) {
        for (size_t i = 0; i < used->size(); ++i)
            if ((*used)[i] == "KHR_mesh_quantization" && !required.count("KHR_mesh_quantization"))
                error("NON_REQUIRED_EXTENSION", ptr("/extensionsUsed", i), "Extension 'KHR_mesh_quantization' cannot be optional.");
    }
    quantization_ = extensions_used_.count("KHR_mesh_quantization") > 0;
}

bool Validator::parse_version(const std::string& s, int64_t& major, int64_t& minor) {
    const size_t dot = s.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == s.size()) return false;
    auto digits = [](std::string_view d) { return !d.empty() && d.size() < 10 && std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; }); };
    if (!digits(std::string_view(s).substr(0, dot)) || !digits(std::string_view(s).substr(dot + 1))) return false;
    major = std::stoll(s.substr(0, dot));
    minor = std::stoll(s.substr(dot + 1));
    return true;
}

void Validator::check_asset() {
    const json* asset = get_object(root_, "", "asset", true);
    if (!asset) return;
    const std::string p = "/asset";
    check_common(*asset, p, Loc::Asset);
    get_string(*asset, p, "copyright", false);
    get_string(*asset, p, "generator", false);
    int64_t major = 0, minor = 0, min_major = 0, min_minor = 0;
    bool have_version = false;
    if (const std::string* version = get_string(*asset, p, "version", true)) {
        if (!parse_version(*version, major, minor)) {
            error("PATTERN_MISMATCH", ptr(p, "version"), "Value '" + *version + "' does not match regexp pattern '^([0-9]+)\\.([0-9]+)$'.");
        } else if (major != 2) {
            error("UNKNOWN_ASSET_MAJOR_VERSION", ptr(p, "version"), "Unknown glTF major asset version: " + std::to_string(major) + ".");
        } else {
            have_version = true;
        }
    }
    if (const std::string* min_version = get_string(*asset, p, "minVersion", false)) {
        if (!parse_version(*min_version, min_major, min_minor)) {
            error("PATTERN_MISMATCH", ptr(p, "minVersion"), "Value '" + *min_version + "' does not match regexp pattern '^([0-9]+)\\.([0-9]+)$'.");
        } else if (have_version && (min_major > major || (min_major == major && min_minor > minor))) {
            error("ASSET_MIN_VERSION_GREATER_THAN_VERSION", ptr(p, "minVersion"), "Asset minVersion is greater than version.");
        }
    }
}

// Root-level extension objects other files refer to: KHR_lights_punctual lights and
// KHR_materials_variants variants.
void Validator::check_root_extensions() {
    if (const json* lights_ext = extension(root_, "KHR_lights_punctual")) {
        have_lights_ext_ = true;
        const std::string p = extension_ptr("", "KHR_lights_punctual");
        if (const json* lights = get_array(*lights_ext, p, "lights", true)) {
            light_count_ = lights->size();
            for (size_t i = 0; i < lights->size(); ++i) {
                const std::string lp = ptr(ptr(p, "lights"), i);
                if (!(*lights)[i].is_object()) { type_mismatch(lp, (*lights)[i], "object"); continue; }
                check_light((*lights)[i], lp);
            }
        }
    }
    if (const json* variants_ext = extension(root_, "KHR_materials_variants")) {
        have_variants_ext_ = true;
        const std::string p = extension_ptr("", "KHR_materials_variants");
        if (const json* variants = get_array(*variants_ext, p, "variants", true)) {
            variant_count_ = variants->size();
            for (size_t i = 0; i < variants->size(); ++i) {
                const std::string vp = ptr(ptr(p, "variants"), i);
                if (!(*variants)[i].is_object()) { type_mismatch(vp, (*variants)[i], "object"); continue; }
                get_string((*variants)[i], vp, "name", true);
            }
        }
    }
}

void Validator::check_light(const json& light, const std::string& p) {
    check_common(light, p, Loc::Other);
    get_numbers(light, p, "color", false, {3}, kUnitInterval);
    get_number(light, p, "intensity", false, kNonNegative);
    get_number(light, p, "range", false, kPositive);
    const std::string* type = get_string(light, p, "type", true);
    const json* spot = get_object(light, p, "spot", false);
    if (type && *type == "spot" && !member(light, "spot")) undefined(p, "spot");
    if (spot && type && *type == "spot") {
        const std::string sp = ptr(p, "spot");
        const auto inner = get_number(*spot, sp, "innerConeAngle", false, Range{0.0, kPi / 2, false, true});
        const auto outer = get_number(*spot, sp, "outerConeAngle", false, Range{0.0, kPi / 2, true, false});
        if (inner.value_or(0.0) >= outer.value_or(kPi / 4) && (inner || outer))
            error("KHR_LIGHTS_PUNCTUAL_LIGHT_SPOT_ANGLES", sp, "outerConeAngle is less than or equal to innerConeAngle.");
    }
}

}  // namespace obscura::gltf_validation

namespace obscura {

std::vector<GltfIssue> validate_gltf_file(const std::string& path) {
    try {
        return gltf_validation::Validator(path).run();
    } catch (const std::bad_alloc&) {
        return {{"IO_ERROR", "", "Out of memory while validating (declared sizes too large)."}};
    } catch (const std::exception& e) {
        return {{"IO_ERROR", "", std::string("Validation failed: ") + e.what()}};
    }
}

void require_valid_gltf(const std::string& path) {
    const std::vector<GltfIssue> issues = validate_gltf_file(path);
    if (issues.empty()) return;
    const GltfIssue& first = issues.front();
    std::string message = path + ": " + first.message;
    if (!first.pointer.empty()) message += " at " + first.pointer;
    message += " [" + first.code + "]";
    if (issues.size() > 1)
        message += " (and " + std::to_string(issues.size() - 1) + " more error" + (issues.size() > 2 ? "s" : "") + ")";
    throw Error(message);
}

}  // namespace obscura
