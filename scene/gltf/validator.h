#pragma once
// The glTF validator's internals, shared by the files of scene/gltf/ (the public API is
// scene/gltf_validator.h, which says what is checked and why).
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
//
// Where things live: container.cpp (the file, the GLB container, JSON, the document walk, the
// public entry points), schema.cpp (JSON pointers, issue reporting, typed member access, extension
// locations), uris_images.cpp (URIs, images, samplers, textures), buffers_accessors.cpp (accessor
// formats, buffers, bufferViews, accessors), materials.cpp, meshes.cpp, nodes_animations.cpp
// (nodes, skins, cameras, animations, scenes), accessor_data.cpp (accessor contents).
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

#include "core/encoding.h"
#include "core/error.h"
#include "scene/data_uri.h"
#include "scene/gltf_normalise.h"
#include "scene/uri_policy.h"

namespace obscura::gltf_validation {

using json = nlohmann::json;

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

// Accessor formats (buffers_accessors.cpp).
int component_size(int64_t ct);
int type_components(std::string_view type);
bool is_matrix(std::string_view type);
int64_t element_length(std::string_view type, int64_t ct);
int64_t last_element_length(std::string_view type, int64_t ct);
int64_t component_offset(std::string_view type, int64_t ct, int k);

struct AccessorFormat {
    std::string type;
    int64_t component_type = -1;
    bool normalized = false;
    bool operator==(const AccessorFormat&) const = default;
};
std::string format_name(const AccessorFormat& f);

// ---------------------------------------------------------------------------------------------
// JSON pointers and value descriptions (schema.cpp)

std::string ptr(const std::string& base, std::string_view key);
std::string ptr(const std::string& base, size_t index);
std::string object_ptr(const std::string& p);
std::string describe(const json& v);
std::string number_text(double v);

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
// URIs (uris_images.cpp)

enum class UriKind { Data, Relative, NonRelative, Invalid };
UriKind classify_uri(std::string_view uri, std::string& why);

// ---------------------------------------------------------------------------------------------
// Where extension objects may appear (schema.cpp has the known extensions).

enum class Loc {
    Root, Accessor, Animation, AnimationChannel, AnimationChannelTarget, AnimationSampler, Asset, Buffer,
    BufferView, Camera, Image, Material, Mesh, MeshPrimitive, Node, Sampler, Scene, Skin, Texture,
    TextureInfo, Other
};

// ---------------------------------------------------------------------------------------------
// Summaries of checked objects, used by later objects and by the data checks.

struct BufferInfo {
    int64_t byte_length = -1;
    bool has_data = false;
    std::vector<uint8_t> data;
};

enum class ViewUsage { None, Vertex, Index };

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

class Validator {
  public:
    explicit Validator(std::string path) : path_(std::move(path)) {}
    std::vector<GltfIssue> run();

  private:
    // ---- issue reporting: schema.cpp

    void error(std::string code, std::string pointer, std::string message);
    void undefined(const std::string& p, std::string_view key);
    void type_mismatch(const std::string& p, const json& v, const char* expected);
    void out_of_range(const std::string& p, const std::string& value);
    void unresolved(const std::string& p, int64_t index);

    // ---- container: container.cpp

    bool parse_json(const uint8_t* data, size_t size);
    bool read_glb(const std::vector<uint8_t>& b);

    // ---- typed member access: schema.cpp (each reports the Khronos schema error for a bad value)

    static const json* member(const json& o, std::string_view key);
    const json* get_object(const json& o, const std::string& p, std::string_view key, bool required);
    const json* get_array(const json& o, const std::string& p, std::string_view key, bool required);
    const std::string* get_string(const json& o, const std::string& p, std::string_view key, bool required);
    std::optional<bool> get_bool(const json& o, const std::string& p, std::string_view key);
    int64_t get_int(const json& o, const std::string& p, std::string_view key, bool required, int64_t min, int64_t max,
                    int64_t absent = -1);
    int64_t get_uint(const json& o, const std::string& p, std::string_view key, bool required, int64_t min = 0,
                     int64_t absent = -1);
    int64_t get_index(const json& o, const std::string& p, std::string_view key, bool required);
    std::optional<double> get_number(const json& o, const std::string& p, std::string_view key, bool required,
                                     const Range& range);
    std::vector<double> get_numbers(const json& o, const std::string& p, std::string_view key, bool required,
                                    std::initializer_list<size_t> lengths, const Range& range, bool* present = nullptr,
                                    bool* ok = nullptr);
    std::vector<int64_t> get_indices(const json& o, const std::string& p, std::string_view key, bool required);
    bool resolve(int64_t index, size_t count, const std::string& p);
    size_t root_count(std::string_view key) const;
    // Calls fn(object, pointer, index) for every element of a root array, reporting non-objects.
    template <class F>
    void for_each_root_object(std::string_view key, F&& fn) {
        const json* arr = get_array(root_, "", key, false);
        if (!arr) return;
        // Built by appending: GCC 12 misreports "/" + std::string(key) inlined here (-Wrestrict).
        std::string base = "/";
        base.append(key);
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

    void check_common(const json& o, const std::string& p, Loc loc);
    static const json* extension(const json& o, std::string_view name);
    static std::string extension_ptr(const std::string& p, std::string_view name);

    // ---- the document: container.cpp

    void validate_document();
    void check_extension_lists();
    static bool parse_version(const std::string& s, int64_t& major, int64_t& minor);
    void check_asset();
    void check_root_extensions();
    void check_light(const json& light, const std::string& p);

    // ---- buffers: buffers_accessors.cpp

    void check_buffers();
    void report_unread_resource(const std::string& up, const std::string& uri, const FileRead& read, uint64_t cap, const char* cap_text);
    void load_buffer_uri(BufferInfo& b, const std::string& uri, const std::string& up);
    void check_buffer_views();
    void set_view_usage(int64_t view, ViewUsage usage, const std::string& p);

    // ---- accessors: buffers_accessors.cpp

    void check_accessors();
    void check_accessor(const json& o, const std::string& p, AccessorInfo& a);
    bool link_accessor_view(AccessorInfo& a, const std::string& p);
    void check_sparse(const json& s, const std::string& p, AccessorInfo& a);
    bool link_sparse_part(int64_t view, int64_t offset, int64_t element_size, int64_t count, const std::string& p);
    const AccessorInfo* accessor_at(int64_t index) const;
    const BufferViewInfo* view_of(const AccessorInfo& a) const;

    // ---- images, samplers, textures: uris_images.cpp

    void check_images();
    void check_enabled_image_mime(const std::string& mime, const std::string& p);
    bool load_image_uri(const std::string& uri, const std::string& up, std::vector<uint8_t>& bytes, bool& complete, std::string& data_mime);
    void check_image_bytes(const std::vector<uint8_t>& bytes, bool complete, const std::string* mime, const std::string& data_mime,
                           const std::string& data_ptr, const std::string& p);
    void check_samplers();
    void check_textures();

    // ---- materials: materials.cpp

    enum class TexKind { Plain, Normal, Occlusion };

    void check_texture_info(const json& o, const std::string& p, std::string_view key, TexKind kind, MaterialInfo& m);
    void check_materials();
    void check_material_extensions(const json& o, const std::string& p, MaterialInfo& m);

    // ---- meshes: meshes.cpp

    struct SemanticName {
        std::string base;  // POSITION, TEXCOORD, ...
        int64_t index = -1;  // set index for TEXCOORD_n etc.
        bool valid = false, custom = false;
    };

    static SemanticName parse_semantic(const std::string& s, bool morph);
    std::vector<AccessorFormat> attribute_formats(const std::string& base, bool morph) const;
    void check_meshes();
    int64_t check_primitive(const json& o, const std::string& p, MeshInfo& mesh);
    void link_attribute(const std::string& semantic, int64_t index, const std::string& sp, bool morph, int64_t& vertex_count,
                        const int64_t* base_count, bool register_checks);
    void link_indices(int64_t index, const std::string& ip, int64_t vertex_count);
    void check_primitive_variants(const json& e, const std::string& ep);
    void register_check(size_t accessor, DataCheck kind, const std::string& p, bool cubic = false);

    // ---- nodes, skins, cameras: nodes_animations.cpp

    void check_nodes();
    void check_node_hierarchy();
    int64_t root_of(int64_t node) const;
    bool is_ancestor_or_self(int64_t ancestor, int64_t node) const;
    void check_skins();
    void check_cameras();

    // ---- animations: nodes_animations.cpp

    struct SamplerInfo {
        int64_t input = -1, output = -1;
        std::string interpolation = "LINEAR";
    };

    static bool is_normalized_int_format(const AccessorInfo& a);
    void check_animations();
    void check_sampler(const json& o, const std::string& p, SamplerInfo& s);
    void check_channel(const json& o, const std::string& p, const std::vector<SamplerInfo>& samplers,
                       std::map<std::pair<int64_t, std::string>, size_t>& targets, size_t channel_index);
    static bool valid_json_pointer(const std::string& s);

    // ---- scenes: nodes_animations.cpp

    void check_scenes();

    // ---- accessor contents: accessor_data.cpp

    bool decode_accessor(size_t index, std::vector<double>& values);
    static double read_component(const uint8_t* p, int64_t ct);
    static double normalize(double v, int64_t ct);
    void check_accessor_data();
    void check_values(size_t index, const std::vector<double>& values);
    void run_check(const RegisteredCheck& check, const std::vector<double>& values);
    bool weights_sets_single(const RegisteredCheck& check) const;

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

}  // namespace obscura::gltf_validation
