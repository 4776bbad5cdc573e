// glTF 2.0 structural validator; see gltf_validator.h for what is checked and why.
//
// Organisation: a Validator object reads the container (GLB or JSON), then walks the root arrays in
// dependency order (buffers before bufferViews before accessors before meshes...). Each object is
// checked against its schema while a compact summary (the *Info structs) is recorded, so that later
// objects can check their references and the cross-object rules (accessor fits its bufferView,
// index accessor format, skin joints share a root...). Checks that need buffer contents are
// registered during linking and run at the end over the decoded accessor values.
//
// Robustness rules followed throughout: every JSON value is type-checked before use; every byte
// read goes through a bounds-checked helper; sizes are computed in 128-bit arithmetic so huge
// declared counts cannot overflow; loops over data are bounded by bytes actually present.
#include "scene/gltf_validator.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "scene/data_uri.h"
#include "scene/gltf_normalise.h"
#include "scene/uri_policy.h"

namespace obscura {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

// ---------------------------------------------------------------------------------------------
// GL constants and accessor formats

constexpr int64_t kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123,
                  kUnsignedInt = 5125, kFloat = 5126;
constexpr int64_t kArrayBuffer = 34962, kElementArrayBuffer = 34963;
constexpr double kPi = 3.14159265358979323846;

// Thresholds of the Khronos validator: slightly above the error of 8-bit signed quantization.
constexpr double kUnitLengthThresholdVec3 = 0.00674;
constexpr double kUnitLengthThresholdVec4 = 0.00769;
constexpr double kUnitSumThresholdStep = 0.0039216;
// Normals/tangents shorter than this are treated as "no direction" rather than as non-unit.
constexpr double kZeroVectorLength = 1e-6;

// Past this many issues the file is hopeless; stop collecting to bound time and memory.
constexpr size_t kMaxIssues = 1000;
// Data checks stop reporting one accessor after this many findings of one kind.
constexpr int kMaxReportsPerCheck = 3;
// Accessors without a bufferView (all zeros plus sparse values) are only expanded up to this size.
constexpr int64_t kMaxSyntheticComponents = int64_t(1) << 24;
// External images: only the header matters, so read at most this much.
constexpr size_t kImagePrefixBytes = size_t(1) << 20;
// The largest file (the .gltf/.glb itself, or a buffer it names) a scene may use; images have the
// smaller kMaxImageFileBytes. Without a cap a URI naming a huge (or sparse) file would read for
// minutes and exhaust memory before any check could fail (scene/uri_policy.h says what is read).
constexpr uint64_t kMaxResourceBytes = kMaxSceneFileBytes;
// JSON nesting beyond this is refused before parsing (no glTF needs it; it only costs stack).
constexpr int kMaxJsonDepth = 512;

int component_size(int64_t ct) {
    switch (ct) {
        case kByte: case kUnsignedByte: return 1;
        case kShort: case kUnsignedShort: return 2;
        case kUnsignedInt: case kFloat: return 4;
        default: return 0;
    }
}

const char* component_name(int64_t ct) {
    switch (ct) {
        case kByte: return "BYTE";
        case kUnsignedByte: return "UNSIGNED_BYTE";
        case kShort: return "SHORT";
        case kUnsignedShort: return "UNSIGNED_SHORT";
        case kUnsignedInt: return "UNSIGNED_INT";
        case kFloat: return "FLOAT";
        default: return "UNKNOWN";
    }
}

int type_components(std::string_view type) {
    if (type == "SCALAR") return 1;
    if (type == "VEC2") return 2;
    if (type == "VEC3") return 3;
    if (type == "VEC4" || type == "MAT2") return 4;
    if (type == "MAT3") return 9;
    if (type == "MAT4") return 16;
    return 0;
}

bool is_matrix(std::string_view type) { return type == "MAT2" || type == "MAT3" || type == "MAT4"; }

// Rows of a matrix type (columns are stored padded to 4 bytes), 0 for non-matrices.
int matrix_rows(std::string_view type) { return type == "MAT2" ? 2 : type == "MAT3" ? 3 : type == "MAT4" ? 4 : 0; }

// Byte length of one element; matrix columns start on 4-byte boundaries (glTF 2.0, 3.6.2.4).
int64_t element_length(std::string_view type, int64_t ct) {
    const int size = component_size(ct), comps = type_components(type);
    if (size == 0 || comps == 0) return 0;
    if (const int rows = matrix_rows(type)) {
        const int column = (rows * size + 3) / 4 * 4;
        return int64_t(column) * rows;
    }
    return int64_t(comps) * size;
}

// Bytes the last element occupies: the padding after a matrix's last column need not be present.
int64_t last_element_length(std::string_view type, int64_t ct) {
    if (const int rows = matrix_rows(type)) {
        const int size = component_size(ct);
        return element_length(type, ct) - ((rows * size + 3) / 4 * 4 - rows * size);
    }
    return element_length(type, ct);
}

// Byte offset of component k inside an element.
int64_t component_offset(std::string_view type, int64_t ct, int k) {
    const int size = component_size(ct);
    if (const int rows = matrix_rows(type)) {
        const int column = (rows * size + 3) / 4 * 4;
        return int64_t(k / rows) * column + int64_t(k % rows) * size;
    }
    return int64_t(k) * size;
}

struct AccessorFormat {
    std::string type;
    int64_t component_type = -1;
    bool normalized = false;
    bool operator==(const AccessorFormat&) const = default;
};

std::string format_name(const AccessorFormat& f) {
    return "{" + f.type + ", " + component_name(f.component_type) + (f.normalized ? " normalized" : "") + "}";
}

// ---------------------------------------------------------------------------------------------
// JSON pointers and value descriptions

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

// An inclusive or exclusive numeric interval for schema ranges.
struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;
    bool contains(double v) const {
        if (!std::isfinite(v)) return false;
        if (lo_open ? !(v > lo) : !(v >= lo)) return false;
        if (hi_open ? !(v < hi) : !(v <= hi)) return false;
        return true;
    }
};
constexpr Range kAnyNumber{};
constexpr Range kUnitInterval{0.0, 1.0};
constexpr Range kNonNegative{0.0, std::numeric_limits<double>::infinity()};
constexpr Range kPositive{0.0, std::numeric_limits<double>::infinity(), true, false};

// ---------------------------------------------------------------------------------------------
// Byte helpers

bool ends_with_ci(std::string_view s, std::string_view suffix) {
    if (s.size() < suffix.size()) return false;
    for (size_t i = 0; i < suffix.size(); ++i)
        if (std::tolower((unsigned char)s[s.size() - suffix.size() + i]) != std::tolower((unsigned char)suffix[i]))
            return false;
    return true;
}

uint32_t read_u32le(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }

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

// ---------------------------------------------------------------------------------------------
// URIs

enum class UriKind { Data, Relative, NonRelative, Invalid };

// Classifies a URI (RFC 3986): data:, a relative reference to resolve against the file's folder,
// an absolute URI of another scheme (not fetched), or malformed.
UriKind classify_uri(std::string_view uri, std::string& why) {
    const size_t stop = uri.find_first_of(":/?#");
    if (stop != std::string_view::npos && uri[stop] == ':') {
        if (stop == 0) { why = "Invalid empty scheme"; return UriKind::Invalid; }
        const std::string_view scheme = uri.substr(0, stop);
        bool valid = std::isalpha((unsigned char)scheme[0]) != 0;
        for (char c : scheme)
            if (!(std::isalnum((unsigned char)c) || c == '+' || c == '-' || c == '.')) valid = false;
        if (!valid) { why = "Illegal scheme character"; return UriKind::Invalid; }
        std::string lower(scheme);
        for (char& c : lower) c = char(std::tolower((unsigned char)c));
        return lower == "data" ? UriKind::Data : UriKind::NonRelative;
    }
    std::string decoded;
    if (!percent_decode(uri, decoded)) { why = "Invalid URL encoding"; return UriKind::Invalid; }
    return UriKind::Relative;
}

// ---------------------------------------------------------------------------------------------
// Images: recognise the container from its magic bytes, then check the header lightly.

enum class ImageFormat { Unknown, Png, Jpeg, Webp, Ktx2 };

const char* image_mime(ImageFormat f) {
    switch (f) {
        case ImageFormat::Png: return "image/png";
        case ImageFormat::Jpeg: return "image/jpeg";
        case ImageFormat::Webp: return "image/webp";
        case ImageFormat::Ktx2: return "image/ktx2";
        default: return "";
    }
}

ImageFormat detect_image(const std::vector<uint8_t>& b) {
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    static const uint8_t ktx2[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
    if (b.size() >= 8 && std::memcmp(b.data(), png, 8) == 0) return ImageFormat::Png;
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ImageFormat::Jpeg;
    if (b.size() >= 12 && std::memcmp(b.data(), "RIFF", 4) == 0 && std::memcmp(b.data() + 8, "WEBP", 4) == 0)
        return ImageFormat::Webp;
    if (b.size() >= 12 && std::memcmp(b.data(), ktx2, 12) == 0) return ImageFormat::Ktx2;
    return ImageFormat::Unknown;
}

struct ImageProblem {
    std::string code, message;
};

// PNG: the signature must be followed by a complete IHDR chunk with non-zero dimensions.
std::optional<ImageProblem> check_png(const std::vector<uint8_t>& b, bool complete) {
    if (b.size() < 8 + 8 + 13) {
        if (!complete) return std::nullopt;
        return ImageProblem{"IMAGE_UNEXPECTED_EOS", "Unexpected end of image stream."};
    }
    if (read_u32le(b.data() + 8) != 0x0D000000u || std::memcmp(b.data() + 12, "IHDR", 4) != 0)
        return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Missing or malformed IHDR chunk."};
    const uint8_t* d = b.data() + 16;
    const uint32_t w = uint32_t(d[0]) << 24 | uint32_t(d[1]) << 16 | uint32_t(d[2]) << 8 | d[3];
    const uint32_t h = uint32_t(d[4]) << 24 | uint32_t(d[5]) << 16 | uint32_t(d[6]) << 8 | d[7];
    if (w == 0 || h == 0) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Zero image dimensions."};
    return std::nullopt;
}

// JPEG: walk the marker segments up to the first start-of-frame, checking segment lengths.
std::optional<ImageProblem> check_jpeg(const std::vector<uint8_t>& b, bool complete) {
    size_t i = 2;  // after SOI
    const ImageProblem eos{"IMAGE_UNEXPECTED_EOS", "Unexpected end of image stream."};
    while (true) {
        if (i >= b.size()) return complete ? std::optional(eos) : std::nullopt;
        if (b[i] != 0xFF) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG marker."};
        while (i < b.size() && b[i] == 0xFF) ++i;  // fill bytes
        if (i >= b.size()) return complete ? std::optional(eos) : std::nullopt;
        const uint8_t marker = b[i++];
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;  // standalone markers
        if (marker == 0xD9) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. End of image before frame header."};
        if (i + 2 > b.size()) return complete ? std::optional(eos) : std::nullopt;
        const size_t length = size_t(b[i]) << 8 | b[i + 1];
        if (length < 2) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG marker segment length."};
        const bool start_of_frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (start_of_frame) {
            if (length < 8) return ImageProblem{"IMAGE_DATA_INVALID", "Image data is invalid. Invalid JPEG frame header."};
            if (i + 7 > b.size()) return complete ? std::optional(eos) : std::nullopt;
            return std::nullopt;
        }
        i += length;
    }
}

// ---------------------------------------------------------------------------------------------
// Extensions known to the validator and where their objects may appear.

enum class Loc {
    Root, Accessor, Animation, AnimationChannel, AnimationChannelTarget, AnimationSampler, Asset, Buffer,
    BufferView, Camera, Image, Material, Mesh, MeshPrimitive, Node, Sampler, Scene, Skin, Texture,
    TextureInfo, Other
};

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

// ---------------------------------------------------------------------------------------------
// Summaries of checked objects, used by later objects and by the data checks.

struct BufferInfo {
    int64_t byte_length = -1;
    bool has_data = false;
    std::vector<uint8_t> data;
};

enum class ViewUsage { None, Vertex, Index };
const char* usage_name(ViewUsage u) { return u == ViewUsage::Vertex ? "VertexBuffer" : u == ViewUsage::Index ? "IndexBuffer" : "None"; }

struct BufferViewInfo {
    bool ok = false;  // resolved buffer and a range that fits it
    int64_t buffer = -1, byte_offset = 0, byte_length = -1, byte_stride = -1, target = -1;
    ViewUsage usage = ViewUsage::None;
    std::set<size_t> strideless_vertex_accessors;  // for MESH_PRIMITIVE_ACCESSOR_WITHOUT_BYTESTRIDE
};

struct SparseInfo {
    bool present = false, ok = false;
    int64_t count = -1;
    int64_t indices_view = -1, indices_offset = 0, indices_component_type = -1;
    int64_t values_view = -1, values_offset = 0;
};

struct AccessorInfo {
    bool parsed = false;
    int64_t buffer_view = -1, byte_offset = 0, component_type = -1, count = -1;
    bool normalized = false;
    std::string type;
    int components = 0;
    int64_t element_length = 0;
    bool has_min = false, has_max = false;
    std::vector<double> min, max;
    bool fits = false;  // references and byte ranges are valid, so data may be read
    SparseInfo sparse;
    AccessorFormat format() const { return {type, component_type, normalized}; }
    bool is_float() const { return component_type == kFloat; }
};

struct NodeInfo {
    int64_t mesh = -1, skin = -1, camera = -1;
    std::vector<int64_t> children;
    bool has_matrix = false;
    int64_t weights_count = -1;
    int64_t parent = -1;
};

struct MeshInfo {
    int64_t target_count = 0;
    bool skinned = false;  // some primitive has JOINTS_0 and WEIGHTS_0
};

struct MaterialInfo {
    std::vector<std::pair<std::string, int64_t>> tex_coords;  // texture binding pointer, texCoord used
};

// Content checks that depend on how an accessor is used, run once buffer data is known.
enum class DataCheck { Indices, UnitNormal, UnitTangent, ClampedColor, AnimationInput, RotationOutput, InverseBindMatrix, Weights };

struct RegisteredCheck {
    size_t accessor;
    DataCheck kind;
    std::string pointer;
    int64_t max_vertex_index = -1;  // Indices: highest valid vertex index (-1 unknown)
    bool cubic = false;             // RotationOutput: CUBICSPLINE layout (in-tangent, value, out-tangent)
};

// ---------------------------------------------------------------------------------------------

class Validator {
  public:
    explicit Validator(std::string path) : path_(std::move(path)) {}

    std::vector<GltfIssue> run() {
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

  private:
    // ---- issue reporting

    void error(std::string code, std::string pointer, std::string message) {
        if (issues_.size() >= kMaxIssues) return;
        issues_.push_back({std::move(code), std::move(pointer), std::move(message)});
    }
    void undefined(const std::string& p, std::string_view key) {
        error("UNDEFINED_PROPERTY", object_ptr(p), "Property '" + std::string(key) + "' must be defined.");
    }
    void type_mismatch(const std::string& p, const json& v, const char* expected) {
        error("TYPE_MISMATCH", p, "Type mismatch. Property value " + describe(v) + " is not a '" + expected + "'.");
    }
    void out_of_range(const std::string& p, const std::string& value) {
        error("VALUE_NOT_IN_RANGE", p, "Value " + value + " is out of range.");
    }
    void unresolved(const std::string& p, int64_t index) {
        error("UNRESOLVED_REFERENCE", p, "Unresolved reference: " + std::to_string(index) + ".");
    }

    // ---- container

    bool parse_json(const uint8_t* data, size_t size) {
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
    bool read_glb(const std::vector<uint8_t>& b) {
        const size_t size = b.size();
        if (size < 12) {
            error("GLB_UNEXPECTED_END_OF_HEADER", "", "Unexpected end of header.");
            return false;
        }
        const uint32_t magic = read_u32le(b.data()), version = read_u32le(b.data() + 4), length = read_u32le(b.data() + 8);
        if (magic != 0x46546C67u) {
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

        const size_t end = std::min<size_t>(size, length);
        size_t offset = 12;
        bool have_json = false, have_bin = false, json_ok = false;
        std::vector<uint8_t> json_bytes;
        int chunk_index = 0;
        while (offset < end) {
            if (end - offset < 8) {
                error("GLB_UNEXPECTED_END_OF_CHUNK_HEADER", "", "Unexpected end of chunk header.");
                return false;
            }
            const uint32_t chunk_length = read_u32le(b.data() + offset), chunk_type = read_u32le(b.data() + offset + 4);
            offset += 8;
            if (chunk_length % 4 != 0)
                error("GLB_CHUNK_LENGTH_UNALIGNED", "", "Length of " + hex32(chunk_type) + " chunk is not aligned to 4-byte boundaries.");
            if (uint64_t(offset) + chunk_length > length) {
                error("GLB_CHUNK_TOO_BIG", "", "Chunk (" + hex32(chunk_type) + ") length (" + std::to_string(chunk_length) + ") does not fit total GLB length.");
                return false;
            }
            if (uint64_t(offset) + chunk_length > size) {
                error("GLB_UNEXPECTED_END_OF_CHUNK_DATA", "", "Unexpected end of chunk data.");
                return false;
            }
            const uint8_t* data = b.data() + offset;
            constexpr uint32_t kJson = 0x4E4F534Au, kBin = 0x004E4942u;
            if (chunk_index == 0 && chunk_type != kJson)
                error("GLB_UNEXPECTED_FIRST_CHUNK", "", "First chunk must be of JSON type. Found " + hex32(chunk_type) + " instead.");
            if (chunk_type == kJson) {
                if (have_json) {
                    error("GLB_DUPLICATE_CHUNK", "", "Chunk of type " + hex32(chunk_type) + " has already been used.");
                } else {
                    have_json = true;
                    if (chunk_length == 0) error("GLB_EMPTY_CHUNK", "", "Chunk (" + hex32(chunk_type) + ") cannot have zero length.");
                    else if (chunk_index == 0) { json_bytes.assign(data, data + chunk_length); json_ok = true; }
                }
            } else if (chunk_type == kBin) {
                if (have_bin) {
                    error("GLB_DUPLICATE_CHUNK", "", "Chunk of type " + hex32(chunk_type) + " has already been used.");
                } else {
                    have_bin = true;
                    bin_.assign(data, data + chunk_length);
                    has_bin_ = true;
                }
            }
            offset += chunk_length;
            ++chunk_index;
        }
        if (size < length && offset >= end) length_mismatch();
        if (!have_json) {
            error("GLB_MISSING_JSON_CHUNK", "", "The GLB container has no JSON chunk.");
            return false;
        }
        if (!json_ok) return false;
        // JSON chunk padding is trailing spaces, which the JSON grammar allows.
        return parse_json(json_bytes.data(), json_bytes.size());
    }

    // ---- typed member access (each reports the Khronos schema error for a bad value)

    static const json* member(const json& o, std::string_view key) {
        if (!o.is_object()) return nullptr;
        const auto it = o.find(key);
        return it == o.end() ? nullptr : &*it;
    }

    const json* get_object(const json& o, const std::string& p, std::string_view key, bool required) {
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
    const json* get_array(const json& o, const std::string& p, std::string_view key, bool required) {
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

    const std::string* get_string(const json& o, const std::string& p, std::string_view key, bool required) {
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

    std::optional<bool> get_bool(const json& o, const std::string& p, std::string_view key) {
        const json* v = member(o, key);
        if (!v) return std::nullopt;
        if (!v->is_boolean()) {
            type_mismatch(ptr(p, key), *v, "boolean");
            return std::nullopt;
        }
        return v->get<bool>();
    }

    // An integer in [min, max]; `absent` when missing or invalid.
    int64_t get_int(const json& o, const std::string& p, std::string_view key, bool required, int64_t min, int64_t max,
                    int64_t absent = -1) {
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
    int64_t get_uint(const json& o, const std::string& p, std::string_view key, bool required, int64_t min = 0,
                     int64_t absent = -1) {
        return get_int(o, p, key, required, min, std::numeric_limits<int64_t>::max(), absent);
    }
    int64_t get_index(const json& o, const std::string& p, std::string_view key, bool required) {
        return get_int(o, p, key, required, 0, std::numeric_limits<int64_t>::max(), -1);
    }

    std::optional<double> get_number(const json& o, const std::string& p, std::string_view key, bool required,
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
    std::vector<double> get_numbers(const json& o, const std::string& p, std::string_view key, bool required,
                                    std::initializer_list<size_t> lengths, const Range& range, bool* present = nullptr,
                                    bool* ok = nullptr) {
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
    std::vector<int64_t> get_indices(const json& o, const std::string& p, std::string_view key, bool required) {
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
    bool resolve(int64_t index, size_t count, const std::string& p) {
        if (index < 0) return false;
        if (uint64_t(index) >= count) {
            unresolved(p, index);
            return false;
        }
        return true;
    }

    size_t root_count(std::string_view key) const {
        const json* v = member(root_, key);
        return v && v->is_array() ? v->size() : 0;
    }

    // Calls fn(object, pointer, index) for every element of a root array, reporting non-objects.
    template <class F>
    void for_each_root_object(std::string_view key, F&& fn) {
        const json* arr = get_array(root_, "", key, false);
        if (!arr) return;
        const std::string base = "/" + std::string(key);
        for (size_t i = 0; i < arr->size(); ++i) {
            const json& o = (*arr)[i];
            const std::string p = ptr(base, i);
            if (!o.is_object()) {
                type_mismatch(p, o, "object");
                continue;
            }
            fn(o, p, i);
        }
    }

    // name, extensions (declared, allowed here, objects) and extras, common to all glTF objects.
    void check_common(const json& o, const std::string& p, Loc loc) {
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
    static const json* extension(const json& o, std::string_view name) {
        const json* ext = member(o, "extensions");
        if (!ext || !ext->is_object()) return nullptr;
        const json* e = member(*ext, name);
        return e && e->is_object() ? e : nullptr;
    }
    static std::string extension_ptr(const std::string& p, std::string_view name) { return ptr(ptr(p, "extensions"), name); }

    // ---- the document

    void validate_document() {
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

    void check_extension_lists() {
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

    static bool parse_version(const std::string& s, int64_t& major, int64_t& minor) {
        const size_t dot = s.find('.');
        if (dot == std::string::npos || dot == 0 || dot + 1 == s.size()) return false;
        auto digits = [](std::string_view d) { return !d.empty() && d.size() < 10 && std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; }); };
        if (!digits(std::string_view(s).substr(0, dot)) || !digits(std::string_view(s).substr(dot + 1))) return false;
        major = std::stoll(s.substr(0, dot));
        minor = std::stoll(s.substr(dot + 1));
        return true;
    }

    void check_asset() {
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
    void check_root_extensions() {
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

    void check_light(const json& light, const std::string& p) {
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

    // ---- buffers

    void check_buffers() {
        buffers_.resize(root_count("buffers"));
        for_each_root_object("buffers", [&](const json& o, const std::string& p, size_t i) {
            check_common(o, p, Loc::Buffer);
            BufferInfo& b = buffers_[i];
            b.byte_length = get_uint(o, p, "byteLength", true, 1);
            const std::string* uri = get_string(o, p, "uri", false);
            if (uri) {
                load_buffer_uri(b, *uri, ptr(p, "uri"));
            } else if (is_glb_ && i == 0) {
                if (!has_bin_) {
                    error("BUFFER_MISSING_GLB_DATA", p, "Buffer refers to an unresolved GLB binary chunk.");
                } else {
                    b.data = std::move(bin_);  // only buffer 0 may use the BIN chunk
                    b.has_data = true;
                    if (b.byte_length > 0 && int64_t(b.data.size()) < b.byte_length)
                        error("BUFFER_GLB_CHUNK_TOO_SMALL", p, "GLB-stored BIN chunk (" + std::to_string(b.data.size()) +
                              " bytes) is smaller than the declared buffer byteLength " + std::to_string(b.byte_length) + ".");
                }
            }
        });
    }

    // A URI the scene may not read (scene/uri_policy.h), or one naming a missing or oversized file.
    void report_unread_resource(const std::string& up, const std::string& uri, const FileRead& read, uint64_t cap, const char* cap_text) {
        if (read.file_size > cap)
            error("IO_ERROR", up, "Resource '" + uri + "' is " + std::to_string(read.file_size) + " bytes, more than the " + cap_text + " may have.");
        else if (read.why == "does not exist")
            error("IO_ERROR", up, "Resource not found (" + uri + ").");
        else
            error("IO_ERROR", up, "Resource '" + uri + "' " + read.why + ".");
    }

    void load_buffer_uri(BufferInfo& b, const std::string& uri, const std::string& up) {
        std::string why;
        switch (classify_uri(uri, why)) {
            case UriKind::Invalid:
                error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
                return;
            case UriKind::NonRelative:
                return;  // not fetched (and not an error)
            case UriKind::Data: {
                const auto data = parse_data_uri(uri, why);
                if (!data) {
                    error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
                    return;
                }
                if (data->media_type != "application/octet-stream" && data->media_type != "application/gltf-buffer") {
                    error("BUFFER_DATA_URI_MIME_TYPE_INVALID", up, "Data URI media type must be 'application/octet-stream' or 'application/gltf-buffer'. Found '" +
                          data->media_type + "' instead.");
                    return;
                }
                b.data = std::move(data->bytes);
                b.has_data = true;
                if (b.byte_length > 0 && int64_t(b.data.size()) != b.byte_length)
                    error("BUFFER_EMBEDDED_BYTELENGTH_MISMATCH", ptr(up.substr(0, up.rfind('/')), "byteLength"),
                          "Actual Data URI encoded data length " + std::to_string(b.data.size()) +
                          " is not equal to the declared buffer byteLength " + std::to_string(b.byte_length) + ".");
                return;
            }
            case UriKind::Relative: {
                std::string decoded;
                percent_decode(uri, decoded);
                // Never more than the declared byteLength: bytes past it belong to no buffer view.
                const uint64_t wanted = b.byte_length > 0 ? uint64_t(b.byte_length) : kMaxResourceBytes;
                const FileRead read = read_scene_resource(path_, decoded, wanted, kMaxResourceBytes, b.data);
                if (!read.ok) {
                    report_unread_resource(up, uri, read, kMaxResourceBytes, "2 GiB a scene resource");
                    return;
                }
                b.has_data = true;
                if (b.byte_length > 0 && int64_t(b.data.size()) < b.byte_length)
                    error("BUFFER_EXTERNAL_BYTELENGTH_MISMATCH", ptr(up.substr(0, up.rfind('/')), "byteLength"),
                          "Actual data length " + std::to_string(b.data.size()) + " is less than the declared buffer byteLength " +
                          std::to_string(b.byte_length) + ".");
                return;
            }
        }
    }

    void check_buffer_views() {
        views_.resize(root_count("bufferViews"));
        for_each_root_object("bufferViews", [&](const json& o, const std::string& p, size_t i) {
            check_common(o, p, Loc::BufferView);
            BufferViewInfo& v = views_[i];
            v.buffer = get_index(o, p, "buffer", true);
            v.byte_offset = get_uint(o, p, "byteOffset", false, 0, 0);
            v.byte_length = get_uint(o, p, "byteLength", true, 1);
            if (const json* stride = member(o, "byteStride")) {
                const int64_t s = get_int(o, p, "byteStride", false, 4, 252);
                if (s > 0 && s % 4 != 0) error("VALUE_MULTIPLE_OF", ptr(p, "byteStride"), "Value " + std::to_string(s) + " is not a multiple of 4.");
                else v.byte_stride = s;
                (void)stride;
            }
            v.target = get_uint(o, p, "target", false);
            const bool resolved = resolve(v.buffer, buffers_.size(), ptr(p, "buffer"));
            if (v.byte_stride > 0 && v.byte_length > 0 && v.byte_stride > v.byte_length)
                error("BUFFER_VIEW_TOO_BIG_BYTE_STRIDE", ptr(p, "byteStride"), "Buffer view's byteStride (" + std::to_string(v.byte_stride) +
                      ") is greater than byteLength (" + std::to_string(v.byte_length) + ").");
            if (v.target == kElementArrayBuffer && v.byte_stride > 0)
                error("BUFFER_VIEW_INVALID_BYTE_STRIDE", ptr(p, "byteStride"), "Only buffer views with raw vertex data can have byteStride.");
            if (v.target == kArrayBuffer) v.usage = ViewUsage::Vertex;
            if (v.target == kElementArrayBuffer) v.usage = ViewUsage::Index;
            if (!resolved || v.byte_length < 1) return;
            const BufferInfo& b = buffers_[size_t(v.buffer)];
            if (b.byte_length < 1) return;
            if (__int128(v.byte_offset) + v.byte_length > b.byte_length) {
                error("BUFFER_VIEW_TOO_LONG", ptr(p, "byteLength"), "BufferView does not fit buffer (" + std::to_string(v.buffer) +
                      ") byteLength (" + std::to_string(b.byte_length) + ").");
                return;
            }
            v.ok = true;
        });
    }

    // Records how a buffer view is used; vertex and index data must not share one (GPU APIs bind
    // them to different targets).
    void set_view_usage(int64_t view, ViewUsage usage, const std::string& p) {
        if (view < 0 || size_t(view) >= views_.size()) return;
        BufferViewInfo& v = views_[size_t(view)];
        if (v.usage == ViewUsage::None) v.usage = usage;
        else if (v.usage != usage)
            error("BUFFER_VIEW_TARGET_OVERRIDE", p, std::string("Override of previously set bufferView target or usage. Initial: '") +
                  usage_name(v.usage) + "', new: '" + usage_name(usage) + "'.");
    }

    // ---- accessors

    void check_accessors() {
        accessors_.resize(root_count("accessors"));
        for_each_root_object("accessors", [&](const json& o, const std::string& p, size_t i) { check_accessor(o, p, accessors_[i]); });
    }

    void check_accessor(const json& o, const std::string& p, AccessorInfo& a) {
        check_common(o, p, Loc::Accessor);
        a.buffer_view = get_index(o, p, "bufferView", false);
        a.byte_offset = get_uint(o, p, "byteOffset", false, 0, 0);
        if (member(o, "byteOffset") && !member(o, "bufferView"))
            error("UNSATISFIED_DEPENDENCY", ptr(p, "byteOffset"), "Dependency failed. 'bufferView' must be defined.");
        a.component_type = get_uint(o, p, "componentType", true);
        if (component_size(a.component_type) == 0) a.component_type = -1;  // unknown values are only warned about
        a.normalized = get_bool(o, p, "normalized").value_or(false);
        if (a.normalized && (a.component_type == kFloat || a.component_type == kUnsignedInt))
            error("ACCESSOR_NORMALIZED_INVALID", ptr(p, "normalized"), "Only (u)byte and (u)short accessors can be normalized.");
        a.count = get_uint(o, p, "count", true, 1);
        if (const std::string* type = get_string(o, p, "type", true)) a.type = *type;
        a.components = type_components(a.type);
        a.element_length = element_length(a.type, a.component_type);

        for (const char* key : {"min", "max"}) {
            bool present = false, ok = false;
            std::vector<double> values = get_numbers(o, p, key, false, {}, kAnyNumber, &present, &ok);
            if (!present) continue;
            if (a.components > 0 && values.size() != size_t(a.components)) {
                error("ARRAY_LENGTH_NOT_IN_LIST", ptr(p, key), "Invalid array length " + std::to_string(values.size()) +
                      ". Valid lengths are: " + std::to_string(a.components) + ".");
                ok = false;
            }
            (std::string_view(key) == "min" ? a.has_min : a.has_max) = true;
            if (ok) (std::string_view(key) == "min" ? a.min : a.max) = std::move(values);
        }

        const int size = component_size(a.component_type);
        if (size > 0 && a.components > 0) {
            if (is_matrix(a.type) && a.byte_offset % 4 != 0)
                error("ACCESSOR_MATRIX_ALIGNMENT", ptr(p, "byteOffset"), "Matrix accessors must be aligned to 4-byte boundaries.");
            else if (a.byte_offset % size != 0)
                error("ACCESSOR_OFFSET_ALIGNMENT", ptr(p, "byteOffset"), "Offset " + std::to_string(a.byte_offset) +
                      " is not a multiple of componentType length " + std::to_string(size) + ".");
        }
        a.parsed = a.count > 0 && size > 0 && a.components > 0;

        bool fits = a.buffer_view < 0;
        if (resolve(a.buffer_view, views_.size(), ptr(p, "bufferView"))) fits = link_accessor_view(a, p);
        if (const json* sparse = get_object(o, p, "sparse", false)) {
            check_sparse(*sparse, ptr(p, "sparse"), a);
            if (!a.sparse.ok) fits = false;
        }
        a.fits = fits && a.parsed;
    }

    // The accessor's bytes must lie inside its bufferView, aligned to the component size.
    bool link_accessor_view(AccessorInfo& a, const std::string& p) {
        const BufferViewInfo& v = views_[size_t(a.buffer_view)];
        const int size = component_size(a.component_type);
        if (!a.parsed || v.byte_length < 1) return false;
        if ((v.byte_offset + a.byte_offset) % size != 0)
            error("ACCESSOR_TOTAL_OFFSET_ALIGNMENT", p, "Accessor's total byteOffset " + std::to_string(v.byte_offset + a.byte_offset) +
                  " isn't a multiple of componentType length " + std::to_string(size) + ".");
        if (v.byte_stride > 0 && v.byte_stride < a.element_length) {
            error("ACCESSOR_SMALL_BYTESTRIDE", p, "Referenced bufferView's byteStride value " + std::to_string(v.byte_stride) +
                  " is less than accessor element's length " + std::to_string(a.element_length) + ".");
            return false;
        }
        const int64_t stride = v.byte_stride > 0 ? v.byte_stride : a.element_length;
        const __int128 length = __int128(stride) * (a.count - 1) + last_element_length(a.type, a.component_type);
        if (__int128(a.byte_offset) + length > v.byte_length) {
            error("ACCESSOR_TOO_LONG", p, "Accessor (offset: " + std::to_string(a.byte_offset) + ", length: " +
                  std::to_string(int64_t(std::min<__int128>(length, std::numeric_limits<int64_t>::max()))) +
                  ") does not fit referenced bufferView [" + std::to_string(a.buffer_view) + "] length " + std::to_string(v.byte_length) + ".");
            return false;
        }
        return v.ok;
    }

    void check_sparse(const json& s, const std::string& p, AccessorInfo& a) {
        SparseInfo& sp = a.sparse;
        sp.present = true;
        check_common(s, p, Loc::Other);
        sp.count = get_uint(s, p, "count", true, 1);
        if (sp.count > 0 && a.count > 0 && sp.count > a.count)
            error("ACCESSOR_SPARSE_COUNT_OUT_OF_RANGE", ptr(p, "count"), "Sparse accessor overrides more elements (" + std::to_string(sp.count) +
                  ") than the base accessor contains (" + std::to_string(a.count) + ").");
        bool ok = sp.count > 0 && sp.count <= a.count;
        if (const json* indices = get_object(s, p, "indices", true)) {
            const std::string ip = ptr(p, "indices");
            check_common(*indices, ip, Loc::Other);
            sp.indices_view = get_index(*indices, ip, "bufferView", true);
            sp.indices_offset = get_uint(*indices, ip, "byteOffset", false, 0, 0);
            sp.indices_component_type = get_uint(*indices, ip, "componentType", true);
            const int isize = sp.indices_component_type == kUnsignedByte || sp.indices_component_type == kUnsignedShort ||
                                      sp.indices_component_type == kUnsignedInt ? component_size(sp.indices_component_type) : 0;
            if (isize == 0) ok = false;
            if (resolve(sp.indices_view, views_.size(), ptr(ip, "bufferView"))) {
                ok = link_sparse_part(sp.indices_view, sp.indices_offset, isize, sp.count, ip) && ok;
            } else {
                ok = false;
            }
        } else {
            ok = false;
        }
        if (const json* values = get_object(s, p, "values", true)) {
            const std::string vp = ptr(p, "values");
            check_common(*values, vp, Loc::Other);
            sp.values_view = get_index(*values, vp, "bufferView", true);
            sp.values_offset = get_uint(*values, vp, "byteOffset", false, 0, 0);
            if (resolve(sp.values_view, views_.size(), ptr(vp, "bufferView"))) {
                ok = link_sparse_part(sp.values_view, sp.values_offset, a.element_length, sp.count, vp) && ok;
            } else {
                ok = false;
            }
        } else {
            ok = false;
        }
        sp.ok = ok && a.parsed;
    }

    // Sparse index and value arrays are tightly packed: no byteStride, and they must fit the view.
    bool link_sparse_part(int64_t view, int64_t offset, int64_t element_size, int64_t count, const std::string& p) {
        const BufferViewInfo& v = views_[size_t(view)];
        bool ok = v.ok;
        if (v.byte_stride > 0) {
            error("BUFFER_VIEW_INVALID_BYTE_STRIDE", ptr(p, "bufferView"), "Only buffer views with raw vertex data can have byteStride.");
            ok = false;
        }
        if (element_size <= 0 || count <= 0 || v.byte_length < 1) return false;
        if (__int128(offset) + __int128(element_size) * count > v.byte_length) {
            error("ACCESSOR_TOO_LONG", p, "Sparse accessor data (offset: " + std::to_string(offset) + ") does not fit referenced bufferView [" +
                  std::to_string(view) + "] length " + std::to_string(v.byte_length) + ".");
            return false;
        }
        return ok;
    }

    const AccessorInfo* accessor_at(int64_t index) const {
        return index >= 0 && size_t(index) < accessors_.size() ? &accessors_[size_t(index)] : nullptr;
    }
    const BufferViewInfo* view_of(const AccessorInfo& a) const {
        return a.buffer_view >= 0 && size_t(a.buffer_view) < views_.size() ? &views_[size_t(a.buffer_view)] : nullptr;
    }

    // ---- images, samplers, textures

    void check_images() {
        image_count_ = root_count("images");
        for_each_root_object("images", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Image);
            const std::string* uri = get_string(o, p, "uri", false);
            const int64_t view = get_index(o, p, "bufferView", false);
            const std::string* mime = get_string(o, p, "mimeType", false);
            const bool has_uri = member(o, "uri") != nullptr, has_view = member(o, "bufferView") != nullptr;
            if (has_uri == has_view) error("ONE_OF_MISMATCH", p, "Exactly one of ('bufferView', 'uri') properties must be defined.");
            if (has_view && !member(o, "mimeType"))
                error("UNSATISFIED_DEPENDENCY", ptr(p, "bufferView"), "Dependency failed. 'mimeType' must be defined.");
            if (mime) check_enabled_image_mime(*mime, p);

            std::vector<uint8_t> bytes;
            bool have_bytes = false, complete = true;
            std::string data_uri_mime;
            if (uri && !has_view) have_bytes = load_image_uri(*uri, ptr(p, "uri"), bytes, complete, data_uri_mime);
            if (has_view && resolve(view, views_.size(), ptr(p, "bufferView"))) {
                const BufferViewInfo& v = views_[size_t(view)];
                if (v.byte_stride > 0)
                    error("IMAGE_BUFFER_VIEW_WITH_BYTESTRIDE", ptr(p, "bufferView"), "bufferView.byteStride must not be defined for buffer views containing image data.");
                if (v.ok && buffers_[size_t(v.buffer)].has_data) {
                    const std::vector<uint8_t>& data = buffers_[size_t(v.buffer)].data;
                    if (__int128(v.byte_offset) + v.byte_length <= __int128(data.size())) {
                        bytes.assign(data.begin() + v.byte_offset, data.begin() + v.byte_offset + v.byte_length);
                        have_bytes = true;
                    }
                }
            }
            if (have_bytes) check_image_bytes(bytes, complete, mime, data_uri_mime, uri && !has_view ? ptr(p, "uri") : p, p);
        });
    }

    // WebP and KTX2 images are only allowed with the extension that introduces them.
    void check_enabled_image_mime(const std::string& mime, const std::string& p) {
        if ((mime == "image/webp" && !extensions_used_.count("EXT_texture_webp")) ||
            (mime == "image/ktx2" && !extensions_used_.count("KHR_texture_basisu")))
            error("IMAGE_NON_ENABLED_MIME_TYPE", p, "'" + mime + "' MIME type requires an extension.");
    }

    bool load_image_uri(const std::string& uri, const std::string& up, std::vector<uint8_t>& bytes, bool& complete, std::string& data_mime) {
        std::string why;
        switch (classify_uri(uri, why)) {
            case UriKind::Invalid:
                error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
                return false;
            case UriKind::NonRelative:
                return false;
            case UriKind::Data: {
                auto data = parse_data_uri(uri, why);
                if (!data) {
                    error("INVALID_URI", up, "Invalid URI '" + uri.substr(0, 64) + "'. Parser output: " + why);
                    return false;
                }
                data_mime = data->media_type;
                bytes = std::move(data->bytes);
                return true;
            }
            case UriKind::Relative: {
                std::string decoded;
                percent_decode(uri, decoded);
                const FileRead read = read_scene_resource(path_, decoded, kImagePrefixBytes, kMaxImageFileBytes, bytes);
                if (!read.ok) {
                    report_unread_resource(up, uri, read, kMaxImageFileBytes, "256 MiB an image file");
                    return false;
                }
                complete = read.file_size == bytes.size();
                return true;
            }
        }
        return false;
    }

    void check_image_bytes(const std::vector<uint8_t>& bytes, bool complete, const std::string* mime, const std::string& data_mime,
                           const std::string& data_ptr, const std::string& p) {
        const ImageFormat format = detect_image(bytes);
        if (format == ImageFormat::Unknown) return;  // unrecognised formats are only a warning
        const std::string detected = image_mime(format);
        if (!data_mime.empty() && data_mime != detected) {
            error("INVALID_URI", data_ptr, "Invalid URI. Parser output: The declared mediatype does not match the embedded content.");
            return;
        }
        if (mime && *mime != detected) {
            error("IMAGE_MIME_TYPE_INVALID", data_ptr, "Recognized image format '" + detected + "' does not match declared image format '" + *mime + "'.");
            return;
        }
        if (!mime) check_enabled_image_mime(detected, p);
        std::optional<ImageProblem> problem;
        if (format == ImageFormat::Png) problem = check_png(bytes, complete);
        if (format == ImageFormat::Jpeg) problem = check_jpeg(bytes, complete);
        if (problem) error(problem->code, p, problem->message);
    }

    void check_samplers() {
        sampler_count_ = root_count("samplers");
        for_each_root_object("samplers", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Sampler);
            for (const char* key : {"magFilter", "minFilter", "wrapS", "wrapT"}) get_uint(o, p, key, false);
        });
    }

    void check_textures() {
        texture_count_ = root_count("textures");
        for_each_root_object("textures", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Texture);
            resolve(get_index(o, p, "sampler", false), sampler_count_, ptr(p, "sampler"));
            resolve(get_index(o, p, "source", false), image_count_, ptr(p, "source"));
            for (const char* name : {"EXT_texture_webp", "KHR_texture_basisu"}) {
                if (const json* e = extension(o, name)) {
                    const std::string ep = extension_ptr(p, name);
                    check_common(*e, ep, Loc::Other);
                    resolve(get_index(*e, ep, "source", false), image_count_, ptr(ep, "source"));
                }
            }
        });
    }

    // ---- materials

    enum class TexKind { Plain, Normal, Occlusion };

    // A textureInfo object: `index` into textures, `texCoord`, and KHR_texture_transform.
    void check_texture_info(const json& o, const std::string& p, std::string_view key, TexKind kind, MaterialInfo& m) {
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

    void check_materials() {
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
    void check_material_extensions(const json& o, const std::string& p, MaterialInfo& m) {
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

    // ---- meshes

    struct SemanticName {
        std::string base;  // POSITION, TEXCOORD, ...
        int64_t index = -1;  // set index for TEXCOORD_n etc.
        bool valid = false, custom = false;
    };

    static SemanticName parse_semantic(const std::string& s, bool morph) {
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

    std::vector<AccessorFormat> attribute_formats(const std::string& base, bool morph) const {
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

    void check_meshes() {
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
    int64_t check_primitive(const json& o, const std::string& p, MeshInfo& mesh) {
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
    void link_attribute(const std::string& semantic, int64_t index, const std::string& sp, bool morph, int64_t& vertex_count,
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

    void link_indices(int64_t index, const std::string& ip, int64_t vertex_count) {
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

    void check_primitive_variants(const json& e, const std::string& ep) {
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

    void register_check(size_t accessor, DataCheck kind, const std::string& p, bool cubic = false) {
        RegisteredCheck c{accessor, kind, p};
        c.cubic = cubic;
        checks_.push_back(std::move(c));
    }

    // ---- nodes, skins, cameras

    void check_nodes() {
        nodes_.resize(root_count("nodes"));
        for_each_root_object("nodes", [&](const json& o, const std::string& p, size_t i) {
            NodeInfo& n = nodes_[i];
            check_common(o, p, Loc::Node);
            n.camera = get_index(o, p, "camera", false);
            resolve(n.camera, root_count("cameras"), ptr(p, "camera"));
            n.children = get_indices(o, p, "children", false);
            for (size_t k = 0; k < n.children.size(); ++k)
                if (n.children[k] >= 0 && !resolve(n.children[k], nodes_.size(), ptr(ptr(p, "children"), k))) n.children[k] = -1;
            n.skin = get_index(o, p, "skin", false);
            resolve(n.skin, root_count("skins"), ptr(p, "skin"));
            n.mesh = get_index(o, p, "mesh", false);
            const bool mesh_ok = resolve(n.mesh, meshes_.size(), ptr(p, "mesh"));
            if (!mesh_ok) n.mesh = -1;

            bool has_matrix = false, has_t = false, has_r = false, has_s = false, rotation_ok = false;
            const std::vector<double> matrix = get_numbers(o, p, "matrix", false, {16}, kAnyNumber, &has_matrix);
            get_numbers(o, p, "translation", false, {3}, kAnyNumber, &has_t);
            const std::vector<double> rotation = get_numbers(o, p, "rotation", false, {4}, Range{-1.0, 1.0}, &has_r, &rotation_ok);
            get_numbers(o, p, "scale", false, {3}, kAnyNumber, &has_s);
            n.has_matrix = has_matrix;
            if (has_matrix && (has_t || has_r || has_s))
                error("NODE_MATRIX_TRS", ptr(p, "matrix"), "A node can have either a matrix or any combination of translation/rotation/scale (TRS) properties.");
            if (matrix.size() == 16 && (matrix[3] != 0.0 || matrix[7] != 0.0 || matrix[11] != 0.0 || matrix[15] != 1.0))
                error("NODE_MATRIX_NON_TRS", ptr(p, "matrix"), "Matrix must be decomposable to TRS.");
            if (rotation_ok && rotation.size() == 4) {
                const double length = std::sqrt(rotation[0] * rotation[0] + rotation[1] * rotation[1] + rotation[2] * rotation[2] + rotation[3] * rotation[3]);
                if (std::abs(length - 1.0) > kUnitLengthThresholdVec4) error("ROTATION_NON_UNIT", ptr(p, "rotation"), "Rotation quaternion must be normalized.");
            }
            bool has_weights = false;
            const std::vector<double> weights = get_numbers(o, p, "weights", false, {}, kAnyNumber, &has_weights);
            if (has_weights) n.weights_count = int64_t(weights.size());
            if (member(o, "skin") && !member(o, "mesh")) error("UNSATISFIED_DEPENDENCY", ptr(p, "skin"), "Dependency failed. 'mesh' must be defined.");
            if (member(o, "weights") && !member(o, "mesh")) error("UNSATISFIED_DEPENDENCY", ptr(p, "weights"), "Dependency failed. 'mesh' must be defined.");
            if (mesh_ok) {
                const MeshInfo& mesh = meshes_[size_t(n.mesh)];
                if (has_weights && n.weights_count != mesh.target_count)
                    error("NODE_WEIGHTS_INVALID", ptr(p, "weights"), "The length of weights array (" + std::to_string(n.weights_count) +
                          ") does not match the number of morph targets (" + std::to_string(mesh.target_count) + ").");
                if (n.skin >= 0 && !mesh.skinned)
                    error("NODE_SKIN_WITH_NON_SKINNED_MESH", p, "Node has skin defined, but mesh has no joints data.");
            }
            if (const json* light = extension(o, "KHR_lights_punctual")) {
                const std::string lp = extension_ptr(p, "KHR_lights_punctual");
                check_common(*light, lp, Loc::Other);
                const int64_t index = get_index(*light, lp, "light", true);
                if (!have_lights_ext_) error("UNSATISFIED_DEPENDENCY", lp, "Dependency failed. '/extensions/KHR_lights_punctual' must be defined.");
                else resolve(index, light_count_, ptr(lp, "light"));
            }
            if (const json* visibility = extension(o, "KHR_node_visibility")) {
                const std::string vp = extension_ptr(p, "KHR_node_visibility");
                check_common(*visibility, vp, Loc::Other);
                get_bool(*visibility, vp, "visible");
            }
        });
        // Parents: each node may be the child of one node only.
        for (size_t i = 0; i < nodes_.size(); ++i) {
            for (size_t k = 0; k < nodes_[i].children.size(); ++k) {
                const int64_t c = nodes_[i].children[k];
                if (c < 0) continue;
                NodeInfo& child = nodes_[size_t(c)];
                if (child.parent >= 0) {
                    error("NODE_PARENT_OVERRIDE", ptr(ptr(ptr("/nodes", i), "children"), k), "Value overrides parent of node " + std::to_string(c) + ".");
                    continue;
                }
                child.parent = int64_t(i);
            }
        }
    }

    // Loops in the parent chain (every node has at most one parent, so walking up terminates
    // unless it cycles). Nodes on a cycle are reported.
    void check_node_hierarchy() {
        std::vector<uint8_t> state(nodes_.size(), 0);  // 0 unvisited, 1 on current walk, 2 done
        std::vector<size_t> walk;
        for (size_t start = 0; start < nodes_.size(); ++start) {
            walk.clear();
            int64_t n = int64_t(start);
            while (n >= 0 && state[size_t(n)] == 0) {
                state[size_t(n)] = 1;
                walk.push_back(size_t(n));
                n = nodes_[size_t(n)].parent;
            }
            if (n >= 0 && state[size_t(n)] == 1) {
                // n is on the cycle; report the cycle members in order.
                std::vector<size_t> cycle;
                int64_t m = n;
                do {
                    cycle.push_back(size_t(m));
                    m = nodes_[size_t(m)].parent;
                } while (m != n && m >= 0 && cycle.size() <= nodes_.size());
                std::sort(cycle.begin(), cycle.end());
                for (size_t c : cycle) {
                    error("NODE_LOOP", ptr("/nodes", c), "Node is a part of a node loop.");
                    in_loop_.insert(c);
                }
            }
            for (size_t w : walk) state[w] = 2;
        }
    }

    // The topmost ancestor of a node (itself if it is a root); -1 inside a loop.
    int64_t root_of(int64_t node) const {
        int64_t n = node;
        for (size_t steps = 0; steps <= nodes_.size(); ++steps) {
            if (nodes_[size_t(n)].parent < 0) return n;
            n = nodes_[size_t(n)].parent;
        }
        return -1;
    }
    bool is_ancestor_or_self(int64_t ancestor, int64_t node) const {
        int64_t n = node;
        for (size_t steps = 0; n >= 0 && steps <= nodes_.size(); ++steps) {
            if (n == ancestor) return true;
            n = nodes_[size_t(n)].parent;
        }
        return false;
    }

    void check_skins() {
        for_each_root_object("skins", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Skin);
            const int64_t ibm = get_index(o, p, "inverseBindMatrices", false);
            const int64_t skeleton = get_index(o, p, "skeleton", false);
            std::vector<int64_t> joints = get_indices(o, p, "joints", true);
            const std::string jp = ptr(p, "joints");
            for (size_t k = 0; k < joints.size(); ++k)
                if (joints[k] >= 0 && !resolve(joints[k], nodes_.size(), ptr(jp, k))) joints[k] = -1;
            const bool skeleton_ok = resolve(skeleton, nodes_.size(), ptr(p, "skeleton"));
            if (resolve(ibm, accessors_.size(), ptr(p, "inverseBindMatrices"))) {
                const AccessorInfo& a = accessors_[size_t(ibm)];
                const std::string ip = ptr(p, "inverseBindMatrices");
                bool ok = true;
                if (a.component_type >= 0 && a.components > 0 && !(a.type == "MAT4" && a.component_type == kFloat && !a.normalized)) {
                    error("SKIN_IBM_INVALID_FORMAT", ip, "Invalid IBM accessor format '" + format_name(a.format()) + "'. Must be one of ('{MAT4, FLOAT}').");
                    ok = false;
                }
                if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
                    error("SKIN_IBM_ACCESSOR_WITH_BYTESTRIDE", ip, "bufferView.byteStride must not be defined for buffer views used by inverse bind matrices accessors.");
                if (a.count > 0 && a.count < int64_t(joints.size()))
                    error("INVALID_IBM_ACCESSOR_COUNT", ip, "IBM accessor must have at least " + std::to_string(joints.size()) + " elements. Found " + std::to_string(a.count) + ".");
                if (ok) register_check(size_t(ibm), DataCheck::InverseBindMatrix, ip);
            }
            // Joints must form one hierarchy; the skeleton, if given, must be an ancestor of all.
            int64_t common_root = -2;
            bool no_common = false;
            for (int64_t j : joints) {
                if (j < 0 || in_loop_.count(size_t(j))) continue;
                const int64_t r = root_of(j);
                if (r < 0) continue;
                if (common_root == -2) common_root = r;
                else if (common_root != r) no_common = true;
            }
            if (no_common) error("SKIN_NO_COMMON_ROOT", jp, "Joints do not have a common root.");
            else if (skeleton_ok)
                for (int64_t j : joints)
                    if (j >= 0 && !is_ancestor_or_self(skeleton, j)) {
                        error("SKIN_SKELETON_INVALID", ptr(p, "skeleton"), "Skeleton node is not a common root.");
                        break;
                    }
        });
    }

    void check_cameras() {
        for_each_root_object("cameras", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Camera);
            get_string(o, p, "type", true);
            const json* perspective = get_object(o, p, "perspective", false);
            const json* orthographic = get_object(o, p, "orthographic", false);
            if ((member(o, "perspective") != nullptr) == (member(o, "orthographic") != nullptr))
                error("ONE_OF_MISMATCH", p, "Exactly one of ('orthographic', 'perspective') properties must be defined.");
            if (perspective) {
                const std::string pp = ptr(p, "perspective");
                check_common(*perspective, pp, Loc::Other);
                get_number(*perspective, pp, "aspectRatio", false, kPositive);
                get_number(*perspective, pp, "yfov", true, kPositive);
                const auto znear = get_number(*perspective, pp, "znear", true, kPositive);
                const auto zfar = get_number(*perspective, pp, "zfar", false, kPositive);
                if (znear && zfar && *zfar <= *znear) error("CAMERA_ZFAR_LEQUAL_ZNEAR", pp, "zfar must be greater than znear.");
            }
            if (orthographic) {
                const std::string op = ptr(p, "orthographic");
                check_common(*orthographic, op, Loc::Other);
                const auto xmag = get_number(*orthographic, op, "xmag", true, kAnyNumber);
                const auto ymag = get_number(*orthographic, op, "ymag", true, kAnyNumber);
                const auto znear = get_number(*orthographic, op, "znear", true, kNonNegative);
                const auto zfar = get_number(*orthographic, op, "zfar", true, kPositive);
                if (znear && zfar && *zfar <= *znear) error("CAMERA_ZFAR_LEQUAL_ZNEAR", op, "zfar must be greater than znear.");
                if ((xmag && *xmag == 0.0) || (ymag && *ymag == 0.0)) error("CAMERA_XMAG_YMAG_ZERO", op, "xmag and ymag must not be zero.");
            }
        });
    }

    // ---- animations

    struct SamplerInfo {
        int64_t input = -1, output = -1;
        std::string interpolation = "LINEAR";
    };

    static bool is_normalized_int_format(const AccessorInfo& a) {
        return a.normalized && (a.component_type == kByte || a.component_type == kUnsignedByte || a.component_type == kShort || a.component_type == kUnsignedShort);
    }

    void check_animations() {
        for_each_root_object("animations", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Animation);
            std::vector<SamplerInfo> samplers;
            if (const json* arr = get_array(o, p, "samplers", true)) {
                const std::string sp = ptr(p, "samplers");
                for (size_t i = 0; i < arr->size(); ++i) {
                    SamplerInfo& s = samplers.emplace_back();
                    const std::string ip = ptr(sp, i);
                    if (!(*arr)[i].is_object()) { type_mismatch(ip, (*arr)[i], "object"); continue; }
                    check_sampler((*arr)[i], ip, s);
                }
            }
            if (const json* arr = get_array(o, p, "channels", true)) {
                const std::string cp = ptr(p, "channels");
                std::map<std::pair<int64_t, std::string>, size_t> targets;
                for (size_t i = 0; i < arr->size(); ++i) {
                    const std::string ip = ptr(cp, i);
                    if (!(*arr)[i].is_object()) { type_mismatch(ip, (*arr)[i], "object"); continue; }
                    check_channel((*arr)[i], ip, samplers, targets, i);
                }
            }
        });
    }

    void check_sampler(const json& o, const std::string& p, SamplerInfo& s) {
        check_common(o, p, Loc::AnimationSampler);
        s.input = get_index(o, p, "input", true);
        s.output = get_index(o, p, "output", true);
        if (const std::string* interpolation = get_string(o, p, "interpolation", false)) s.interpolation = *interpolation;
        const std::string ip = ptr(p, "input"), op = ptr(p, "output");
        if (!resolve(s.input, accessors_.size(), ip)) s.input = -1;
        if (!resolve(s.output, accessors_.size(), op)) s.output = -1;
        if (s.input >= 0) {
            const AccessorInfo& a = accessors_[size_t(s.input)];
            if (a.component_type >= 0 && a.components > 0 && !(a.type == "SCALAR" && a.component_type == kFloat && !a.normalized))
                error("ANIMATION_SAMPLER_INPUT_ACCESSOR_INVALID_FORMAT", ip, "Invalid Animation sampler input accessor format '" + format_name(a.format()) +
                      "'. Must be one of ('{SCALAR, FLOAT}').");
            else register_check(size_t(s.input), DataCheck::AnimationInput, ip);
            if (!a.has_min || !a.has_max)
                error("ANIMATION_SAMPLER_INPUT_ACCESSOR_WITHOUT_BOUNDS", ip, "accessor.min and accessor.max must be defined for animation input accessor.");
            if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
                error("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", ip, "bufferView.byteStride must not be defined for buffer views used by animation sampler accessors.");
            if (s.interpolation == "CUBICSPLINE" && a.count >= 0 && a.count < 2)
                error("ANIMATION_SAMPLER_INPUT_ACCESSOR_TOO_FEW_ELEMENTS", ip, "Animation sampler output accessor with 'CUBICSPLINE' interpolation must have at least 2 elements. Got " +
                      std::to_string(a.count) + ".");
        }
        if (s.output >= 0) {
            const AccessorInfo& a = accessors_[size_t(s.output)];
            if (const BufferViewInfo* v = view_of(a); v && v->byte_stride > 0)
                error("ANIMATION_SAMPLER_ACCESSOR_WITH_BYTESTRIDE", op, "bufferView.byteStride must not be defined for buffer views used by animation sampler accessors.");
        }
    }

    void check_channel(const json& o, const std::string& p, const std::vector<SamplerInfo>& samplers,
                       std::map<std::pair<int64_t, std::string>, size_t>& targets, size_t channel_index) {
        check_common(o, p, Loc::AnimationChannel);
        const int64_t sampler = get_index(o, p, "sampler", true);
        const bool sampler_ok = resolve(sampler, samplers.size(), ptr(p, "sampler"));
        const json* target = get_object(o, p, "target", true);
        if (!target) return;
        const std::string tp = ptr(p, "target");
        check_common(*target, tp, Loc::AnimationChannelTarget);
        const int64_t node = get_index(*target, tp, "node", false);
        const bool node_ok = resolve(node, nodes_.size(), ptr(tp, "node"));
        const std::string* path_value = get_string(*target, tp, "path", true);
        const std::string path = path_value ? *path_value : "";
        std::string pointer_key;
        if (const json* pointer_ext = extension(*target, "KHR_animation_pointer")) {
            const std::string xp = extension_ptr(tp, "KHR_animation_pointer");
            check_common(*pointer_ext, xp, Loc::Other);
            if (const std::string* pointer = get_string(*pointer_ext, xp, "pointer", true)) {
                if (!valid_json_pointer(*pointer))
                    error("PATTERN_MISMATCH", ptr(xp, "pointer"), "Value '" + *pointer + "' does not match regexp pattern '^(?:\\/(?:[^/~]|~0|~1)*)*$'.");
                pointer_key = *pointer;
            }
            if (member(*target, "node"))
                error("KHR_ANIMATION_POINTER_ANIMATION_CHANNEL_TARGET_NODE", xp, "This extension requires the animation channel target node to be undefined.");
        }
        const bool trs = path == "translation" || path == "rotation" || path == "scale";
        if (node_ok) {
            const NodeInfo& n = nodes_[size_t(node)];
            if (trs && n.has_matrix)
                error("ANIMATION_CHANNEL_TARGET_NODE_MATRIX", tp, "Animation channel cannot target TRS properties of a node with defined matrix.");
            if (path == "weights" && (n.mesh < 0 || meshes_[size_t(n.mesh)].target_count == 0))
                error("ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS", tp, "Animation channel cannot target WEIGHTS when mesh does not have morph targets.");
        }
        // Two channels animating the same property of the same node conflict.
        if ((node_ok && (trs || path == "weights")) || !pointer_key.empty()) {
            const auto key = std::make_pair(node_ok ? node : -1, pointer_key.empty() ? path : "pointer:" + pointer_key);
            const auto [it, inserted] = targets.emplace(key, channel_index);
            if (!inserted) error("ANIMATION_DUPLICATE_TARGETS", tp, "Animation channel has the same target as channel " + std::to_string(it->second) + ".");
        }
        if (!sampler_ok) return;
        const SamplerInfo& s = samplers[size_t(sampler)];
        if (s.output < 0 || !(trs || path == "weights")) return;
        const AccessorInfo& out = accessors_[size_t(s.output)];
        const std::string sp = ptr(p, "sampler");
        if (out.component_type < 0 || out.components == 0) return;
        bool format_ok;
        std::string expected;
        if (path == "rotation") {
            format_ok = out.type == "VEC4" && ((out.component_type == kFloat && !out.normalized) || is_normalized_int_format(out));
            expected = "'{VEC4, FLOAT}', '{VEC4, BYTE normalized}', '{VEC4, UNSIGNED_BYTE normalized}', '{VEC4, SHORT normalized}', '{VEC4, UNSIGNED_SHORT normalized}'";
        } else if (path == "weights") {
            format_ok = out.type == "SCALAR" && ((out.component_type == kFloat && !out.normalized) || is_normalized_int_format(out));
            expected = "'{SCALAR, FLOAT}', '{SCALAR, BYTE normalized}', '{SCALAR, UNSIGNED_BYTE normalized}', '{SCALAR, SHORT normalized}', '{SCALAR, UNSIGNED_SHORT normalized}'";
        } else {
            format_ok = out.type == "VEC3" && out.component_type == kFloat && !out.normalized;
            expected = "'{VEC3, FLOAT}'";
        }
        if (!format_ok) {
            error("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_FORMAT", sp, "Invalid animation sampler output accessor format '" + format_name(out.format()) +
                  "' for path '" + path + "'. Must be one of (" + expected + ").");
            return;
        }
        const bool cubic = s.interpolation == "CUBICSPLINE";
        if (s.input >= 0) {
            const AccessorInfo& in = accessors_[size_t(s.input)];
            int64_t per_key = cubic ? 3 : 1;
            if (path == "weights") per_key *= node_ok && nodes_[size_t(node)].mesh >= 0 ? meshes_[size_t(nodes_[size_t(node)].mesh)].target_count : 0;
            if (in.count > 0 && out.count > 0 && per_key > 0 && __int128(in.count) * per_key != out.count)
                error("ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT", sp, "Animation sampler output accessor of count " +
                      std::to_string(int64_t(std::min<__int128>(__int128(in.count) * per_key, std::numeric_limits<int64_t>::max()))) +
                      " expected. Found " + std::to_string(out.count) + ".");
        }
        if (path == "rotation") register_check(size_t(s.output), DataCheck::RotationOutput, sp, cubic);
    }

    static bool valid_json_pointer(const std::string& s) {
        if (s.empty()) return true;
        if (s[0] != '/') return false;
        for (size_t i = 0; i < s.size(); ++i)
            if (s[i] == '~' && (i + 1 >= s.size() || (s[i + 1] != '0' && s[i + 1] != '1'))) return false;
        return true;
    }

    // ---- scenes

    void check_scenes() {
        const size_t scene_count = root_count("scenes");
        for_each_root_object("scenes", [&](const json& o, const std::string& p, size_t) {
            check_common(o, p, Loc::Scene);
            const std::vector<int64_t> roots = get_indices(o, p, "nodes", false);
            for (size_t k = 0; k < roots.size(); ++k) {
                const std::string np = ptr(ptr(p, "nodes"), k);
                if (roots[k] < 0 || !resolve(roots[k], nodes_.size(), np)) continue;
                if (nodes_[size_t(roots[k])].parent >= 0) error("SCENE_NON_ROOT_NODE", np, "Node " + std::to_string(roots[k]) + " is not a root node.");
            }
        });
        resolve(get_index(root_, "", "scene", false), scene_count, "/scene");
    }

    // ---- accessor contents

    // Decodes all components of an accessor (base data plus sparse substitution) into doubles.
    // Returns false when the data is not available; sparse index problems are reported.
    bool decode_accessor(size_t index, std::vector<double>& values) {
        const AccessorInfo& a = accessors_[index];
        if (!a.fits) return false;
        const int64_t comps = a.components;
        const int size = component_size(a.component_type);
        const std::string p = ptr("/accessors", index);
        if (a.buffer_view >= 0) {
            const BufferViewInfo& v = views_[size_t(a.buffer_view)];
            const BufferInfo& b = buffers_[size_t(v.buffer)];
            if (!b.has_data || __int128(v.byte_offset) + v.byte_length > __int128(b.data.size())) return false;
            const uint8_t* base = b.data.data() + v.byte_offset + a.byte_offset;
            const int64_t stride = v.byte_stride > 0 ? v.byte_stride : a.element_length;
            values.resize(size_t(a.count * comps));
            int64_t offsets[16];
            for (int c = 0; c < comps; ++c) offsets[c] = component_offset(a.type, a.component_type, c);
            // One loop per component type keeps the per-value switch out of the hot loop.
            auto decode = [&](auto read) {
                double* out = values.data();
                for (int64_t e = 0; e < a.count; ++e, base += stride)
                    for (int c = 0; c < comps; ++c) *out++ = read(base + offsets[c]);
            };
            switch (a.component_type) {
                case kByte: decode([](const uint8_t* q) { return double(int8_t(q[0])); }); break;
                case kUnsignedByte: decode([](const uint8_t* q) { return double(q[0]); }); break;
                case kShort: decode([](const uint8_t* q) { int16_t x; std::memcpy(&x, q, 2); return double(x); }); break;
                case kUnsignedShort: decode([](const uint8_t* q) { uint16_t x; std::memcpy(&x, q, 2); return double(x); }); break;
                case kUnsignedInt: decode([](const uint8_t* q) { uint32_t x; std::memcpy(&x, q, 4); return double(x); }); break;
                default: decode([](const uint8_t* q) { float x; std::memcpy(&x, q, 4); return double(x); }); break;
            }
        } else {
            if (!a.sparse.present || a.count * comps > kMaxSyntheticComponents) return false;
            values.assign(size_t(a.count * comps), 0.0);
        }
        if (!a.sparse.present) return true;
        const SparseInfo& s = a.sparse;
        const BufferViewInfo& iv = views_[size_t(s.indices_view)];
        const BufferViewInfo& vv = views_[size_t(s.values_view)];
        const BufferInfo& ib = buffers_[size_t(iv.buffer)];
        const BufferInfo& vb = buffers_[size_t(vv.buffer)];
        if (!ib.has_data || !vb.has_data || __int128(iv.byte_offset) + iv.byte_length > __int128(ib.data.size()) ||
            __int128(vv.byte_offset) + vv.byte_length > __int128(vb.data.size()))
            return false;
        const int isize = component_size(s.indices_component_type);
        const uint8_t* indices = ib.data.data() + iv.byte_offset + s.indices_offset;
        const uint8_t* sparse_values = vb.data.data() + vv.byte_offset + s.values_offset;
        int64_t last = -1;
        int reported = 0;
        for (int64_t k = 0; k < s.count; ++k) {
            const int64_t target = int64_t(read_component(indices + k * isize, s.indices_component_type));
            if (last >= 0 && target <= last && reported++ < kMaxReportsPerCheck)
                error("ACCESSOR_SPARSE_INDICES_NON_INCREASING", ptr(p, "sparse"), "Accessor sparse indices element at index " + std::to_string(k) +
                      " is less than or equal to previous: " + std::to_string(target) + " <= " + std::to_string(last) + ".");
            last = target;
            if (target >= a.count) {
                if (reported++ < kMaxReportsPerCheck)
                    error("ACCESSOR_SPARSE_INDEX_OOB", ptr(p, "sparse"), "Accessor sparse indices element at index " + std::to_string(k) +
                          " is greater than or equal to the number of accessor elements: " + std::to_string(target) + " >= " + std::to_string(a.count) + ".");
                continue;
            }
            for (int c = 0; c < comps; ++c)
                values[size_t(target * comps + c)] = read_component(sparse_values + k * a.element_length + component_offset(a.type, a.component_type, c), a.component_type);
        }
        (void)size;
        return true;
    }

    static double read_component(const uint8_t* p, int64_t ct) {
        switch (ct) {
            case kByte: return double(int8_t(p[0]));
            case kUnsignedByte: return double(p[0]);
            case kShort: { int16_t v; std::memcpy(&v, p, 2); return double(v); }
            case kUnsignedShort: { uint16_t v; std::memcpy(&v, p, 2); return double(v); }
            case kUnsignedInt: { uint32_t v; std::memcpy(&v, p, 4); return double(v); }
            case kFloat: { float v; std::memcpy(&v, p, 4); return double(v); }
            default: return 0.0;
        }
    }

    static double normalize(double v, int64_t ct) {
        switch (ct) {
            case kByte: return std::max(v / 127.0, -1.0);
            case kUnsignedByte: return v / 255.0;
            case kShort: return std::max(v / 32767.0, -1.0);
            case kUnsignedShort: return v / 65535.0;
            default: return v;
        }
    }

    void check_accessor_data() {
        std::vector<std::vector<size_t>> checks_by_accessor(accessors_.size());
        for (size_t i = 0; i < checks_.size(); ++i) checks_by_accessor[checks_[i].accessor].push_back(i);
        std::vector<double> values;
        for (size_t i = 0; i < accessors_.size(); ++i) {
            if (issues_.size() >= kMaxIssues) return;
            values.clear();
            if (!decode_accessor(i, values)) continue;
            check_values(i, values);
            for (size_t c : checks_by_accessor[i]) run_check(checks_[c], values);
        }
    }

    // Usage-independent content rules: finite floats, declared min/max equal the actual ones.
    void check_values(size_t index, const std::vector<double>& values) {
        const AccessorInfo& a = accessors_[index];
        const std::string p = ptr("/accessors", index);
        const size_t comps = size_t(a.components);
        int invalid = 0;
        std::vector<double> lo(comps, std::numeric_limits<double>::infinity()), hi(comps, -std::numeric_limits<double>::infinity());
        for (size_t e = 0; e + comps <= values.size(); e += comps) {
            for (size_t c = 0; c < comps; ++c) {
                const double v = values[e + c];
                if (!std::isfinite(v)) {
                    if (invalid++ < kMaxReportsPerCheck) error("ACCESSOR_INVALID_FLOAT", p, "Accessor element at index " + std::to_string(e + c) + " is " + number_text(v) + ".");
                    continue;
                }
                lo[c] = std::min(lo[c], v);
                hi[c] = std::max(hi[c], v);
            }
        }
        // Declared float bounds are compared at float precision (they are meant to be float values).
        auto declared = [&](double d) { return a.is_float() ? double(float(d)) : d; };
        auto count_outside = [&](size_t c, double bound, bool below) {
            size_t n = 0;
            for (size_t k = c; k < values.size(); k += comps)
                if (std::isfinite(values[k]) && (below ? values[k] < bound : values[k] > bound)) ++n;
            return n;
        };
        if (a.min.size() == comps) {
            for (size_t c = 0; c < comps; ++c) {
                const double d = declared(a.min[c]);
                if (std::isfinite(lo[c]) && d != lo[c]) {
                    const std::string mp = ptr(ptr(p, "min"), c);
                    error("ACCESSOR_MIN_MISMATCH", mp, "Declared minimum value for this component (" + number_text(a.min[c]) + ") does not match actual minimum (" + number_text(lo[c]) + ").");
                    if (const size_t n = count_outside(c, d, true))
                        error("ACCESSOR_ELEMENT_OUT_OF_MIN_BOUND", mp, "Accessor contains " + std::to_string(n) + " element(s) less than declared minimum value " + number_text(a.min[c]) + ".");
                }
            }
        }
        if (a.max.size() == comps) {
            for (size_t c = 0; c < comps; ++c) {
                const double d = declared(a.max[c]);
                if (std::isfinite(hi[c]) && d != hi[c]) {
                    const std::string mp = ptr(ptr(p, "max"), c);
                    error("ACCESSOR_MAX_MISMATCH", mp, "Declared maximum value for this component (" + number_text(a.max[c]) + ") does not match actual maximum (" + number_text(hi[c]) + ").");
                    if (const size_t n = count_outside(c, d, false))
                        error("ACCESSOR_ELEMENT_OUT_OF_MAX_BOUND", mp, "Accessor contains " + std::to_string(n) + " element(s) greater than declared maximum value " + number_text(a.max[c]) + ".");
                }
            }
        }
    }

    void run_check(const RegisteredCheck& check, const std::vector<double>& values) {
        const AccessorInfo& a = accessors_[check.accessor];
        const size_t comps = size_t(a.components);
        const size_t count = values.size() / std::max<size_t>(comps, 1);
        const std::string& p = check.pointer;
        auto value = [&](size_t e, size_t c) { return a.is_float() ? values[e * comps + c] : normalize(values[e * comps + c], a.component_type); };
        int reports = 0;
        auto report = [&](const char* code, const std::string& message) {
            if (reports++ < kMaxReportsPerCheck) error(code, p, message);
        };
        switch (check.kind) {
            case DataCheck::Indices: {
                const double restart = a.component_type == kUnsignedByte ? 255.0 : a.component_type == kUnsignedShort ? 65535.0 : 4294967295.0;
                for (size_t e = 0; e < count; ++e) {
                    const double v = values[e];
                    if (check.max_vertex_index >= -1 && check.max_vertex_index >= 0 && v > double(check.max_vertex_index))
                        report("ACCESSOR_INDEX_OOB", "Indices accessor element at index " + std::to_string(e) + " has value " + number_text(v) +
                               " that is greater than the maximum vertex index available (" + std::to_string(check.max_vertex_index) + ").");
                    if (v == restart)
                        report("ACCESSOR_INDEX_PRIMITIVE_RESTART", "Indices accessor contains primitive restart value (" + number_text(v) + ") at index " + std::to_string(e) + ".");
                }
                break;
            }
            case DataCheck::UnitNormal:
            case DataCheck::UnitTangent: {
                if (comps < 3) break;
                for (size_t e = 0; e < count; ++e) {
                    const double x = value(e, 0), y = value(e, 1), z = value(e, 2);
                    const double length = std::sqrt(x * x + y * y + z * z);
                    // Deviation from Khronos: exporters write zero vectors for degenerate faces;
                    // they carry no direction to get wrong, and the loader regenerates them.
                    const bool zero = length < kZeroVectorLength;
                    if (std::isfinite(length) && !zero && std::abs(length - 1.0) > kUnitLengthThresholdVec3)
                        report("ACCESSOR_VECTOR3_NON_UNIT", "Vector3 at accessor indices " + std::to_string(e * comps) + ".." + std::to_string(e * comps + 2) +
                               " is not of unit length: " + number_text(length) + ".");
                    if (check.kind == DataCheck::UnitTangent && comps == 4) {
                        const double w = value(e, 3);
                        if (w != 1.0 && w != -1.0)
                            report("ACCESSOR_INVALID_SIGN", "Vector3 with sign at accessor indices " + std::to_string(e * comps) + ".." + std::to_string(e * comps + 3) +
                                   " has invalid w component: " + number_text(w) + ". Must be 1.0 or -1.0.");
                    }
                }
                break;
            }
            case DataCheck::ClampedColor:
                for (size_t k = 0; k < values.size(); ++k)
                    if (values[k] < 0.0 || values[k] > 1.0)
                        report("ACCESSOR_NON_CLAMPED", "Accessor element at index " + std::to_string(k) + " is not clamped to 0..1 range: " + number_text(values[k]) + ".");
                break;
            case DataCheck::AnimationInput: {
                double last = -1.0;
                bool have_last = false;
                for (size_t k = 0; k < values.size(); ++k) {
                    const double v = values[k];
                    if (!std::isfinite(v)) continue;
                    if (v < 0.0) {
                        report("ACCESSOR_ANIMATION_INPUT_NEGATIVE", "Animation input accessor element at index " + std::to_string(k) + " is negative: " + number_text(v) + ".");
                        continue;
                    }
                    if (have_last && v <= last)
                        report("ACCESSOR_ANIMATION_INPUT_NON_INCREASING", "Animation input accessor element at index " + std::to_string(k) +
                               " is less than or equal to previous: " + number_text(v) + " <= " + number_text(last) + ".");
                    last = v;
                    have_last = true;
                }
                break;
            }
            case DataCheck::RotationOutput: {
                if (comps != 4) break;
                for (size_t e = 0; e < count; ++e) {
                    if (check.cubic && e % 3 != 1) continue;  // tangents need not be unit
                    double sum = 0.0;
                    for (size_t c = 0; c < 4; ++c) sum += value(e, c) * value(e, c);
                    const double length = std::sqrt(sum);
                    if (std::isfinite(length) && std::abs(length - 1.0) > kUnitLengthThresholdVec4)
                        report("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION", "Animation sampler output accessor element at indices " +
                               std::to_string(e * 4) + ".." + std::to_string(e * 4 + 3) + " is not of unit length: " + number_text(length) + ".");
                }
                break;
            }
            case DataCheck::InverseBindMatrix: {
                if (comps != 16) break;
                for (size_t e = 0; e < count; ++e)
                    for (size_t c : {3, 7, 11, 15}) {
                        const double v = values[e * 16 + c];
                        if (v != (c == 15 ? 1.0 : 0.0))
                            report("ACCESSOR_INVALID_IBM", "Matrix element at index " + std::to_string(e * 16 + c) + " (component index " + std::to_string(c) +
                                   ") contains invalid value: " + number_text(v) + ".");
                    }
                break;
            }
            case DataCheck::Weights: {
                if (comps != 4) break;
                for (size_t e = 0; e < count; ++e) {
                    double sum = 0.0;
                    for (size_t c = 0; c < 4; ++c) {
                        const double w = value(e, c);
                        if (w < 0.0)
                            report("ACCESSOR_WEIGHTS_NEGATIVE", "Weights accessor element at index " + std::to_string(e * 4 + c) + " (component index " +
                                   std::to_string(c) + ") has negative value " + number_text(w) + ".");
                        sum += w;
                    }
                    // One WEIGHTS set of 4 values tolerates the error of one 8-bit quantization step.
                    if (std::isfinite(sum) && std::abs(sum - 1.0) > kUnitSumThresholdStep && weights_sets_single(check))
                        report("ACCESSOR_WEIGHTS_NON_NORMALIZED", "Weights accessor elements (at indices " + std::to_string(e * 4) + ".." + std::to_string(e * 4 + 3) +
                               ") have non-normalized sum: " + number_text(sum) + ".");
                }
                break;
            }
        }
    }

    // The sum rule applies to all WEIGHTS_n sets together; it is only checked for primitives with
    // exactly one set, registered for WEIGHTS_0 (pointer ".../attributes/WEIGHTS_0").
    bool weights_sets_single(const RegisteredCheck& check) const {
        const std::string attributes_ptr = check.pointer.substr(0, check.pointer.rfind('/'));
        const json* attributes = nullptr;
        try {
            attributes = &root_.at(json::json_pointer(attributes_ptr));
        } catch (const std::exception&) {
            return false;
        }
        return attributes->is_object() && !attributes->contains("WEIGHTS_1");
    }

    // ---- state

    std::string path_;  // the scene file; URIs resolve against its folder (scene/uri_policy.h)
    bool is_glb_ = false;
    bool has_bin_ = false;
    std::vector<uint8_t> bin_;
    json root_;
    std::vector<GltfIssue> issues_;

    std::set<std::string> extensions_used_;
    bool quantization_ = false;
    bool have_lights_ext_ = false, have_variants_ext_ = false;
    size_t light_count_ = 0, variant_count_ = 0;
    size_t image_count_ = 0, sampler_count_ = 0, texture_count_ = 0;

    std::vector<BufferInfo> buffers_;
    std::vector<BufferViewInfo> views_;
    std::vector<AccessorInfo> accessors_;
    std::vector<MaterialInfo> materials_;
    std::vector<MeshInfo> meshes_;
    std::vector<NodeInfo> nodes_;
    std::set<size_t> in_loop_;
    std::vector<RegisteredCheck> checks_;
};

}  // namespace

std::vector<GltfIssue> validate_gltf_file(const std::string& path) {
    try {
        return Validator(path).run();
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
