// Accessor formats, buffers (data URIs and external files), bufferViews and accessors (byte
// ranges, alignment, sparse storage).
#include "scene/gltf/validator.h"

namespace obscura::gltf_validation {

namespace {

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

// Rows of a matrix type (columns are stored padded to 4 bytes), 0 for non-matrices.
int matrix_rows(std::string_view type) { return type == "MAT2" ? 2 : type == "MAT3" ? 3 : type == "MAT4" ? 4 : 0; }

const char* usage_name(ViewUsage u) { return u == ViewUsage::Vertex ? "VertexBuffer" : u == ViewUsage::Index ? "IndexBuffer" : "None"; }

}  // namespace

int component_size(int64_t ct) {
    switch (ct) {
        case kByte: case kUnsignedByte: return 1;
        case kShort: case kUnsignedShort: return 2;
        case kUnsignedInt: case kFloat: return 4;
        default: return 0;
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

std::string format_name(const AccessorFormat& f) {
    return "{" + f.type + ", " + component_name(f.component_type) + (f.normalized ? " normalized" : "") + "}";
}

void Validator::check_buffers() {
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
void Validator::report_unread_resource(const std::string& up, const std::string& uri, const FileRead& read, uint64_t cap, const char* cap_text) {
    if (read.file_size > cap)
        error("IO_ERROR", up, "Resource '" + uri + "' is " + std::to_string(read.file_size) + " bytes, more than the " + cap_text + " may have.");
    else if (read.why == "does not exist")
        error("IO_ERROR", up, "Resource not found (" + uri + ").");
    else
        error("IO_ERROR", up, "Resource '" + uri + "' " + read.why + ".");
}

void Validator::load_buffer_uri(BufferInfo& b, const std::string& uri, const std::string& up) {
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

void Validator::check_buffer_views() {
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
void Validator::set_view_usage(int64_t view, ViewUsage usage, const std::string& p) {
    if (view < 0 || size_t(view) >= views_.size()) return;
    BufferViewInfo& v = views_[size_t(view)];
    if (v.usage == ViewUsage::None) v.usage = usage;
    else if (v.usage != usage)
        error("BUFFER_VIEW_TARGET_OVERRIDE", p, std::string("Override of previously set bufferView target or usage. Initial: '") +
              usage_name(v.usage) + "', new: '" + usage_name(usage) + "'.");
}

void Validator::check_accessors() {
    accessors_.resize(root_count("accessors"));
    for_each_root_object("accessors", [&](const json& o, const std::string& p, size_t i) { check_accessor(o, p, accessors_[i]); });
}

void Validator::check_accessor(const json& o, const std::string& p, AccessorInfo& a) {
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
bool Validator::link_accessor_view(AccessorInfo& a, const std::string& p) {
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

void Validator::check_sparse(const json& s, const std::string& p, AccessorInfo& a) {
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
bool Validator::link_sparse_part(int64_t view, int64_t offset, int64_t element_size, int64_t count, const std::string& p) {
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

const AccessorInfo* Validator::accessor_at(int64_t index) const {
    return index >= 0 && size_t(index) < accessors_.size() ? &accessors_[size_t(index)] : nullptr;
}

const BufferViewInfo* Validator::view_of(const AccessorInfo& a) const {
    return a.buffer_view >= 0 && size_t(a.buffer_view) < views_.size() ? &views_[size_t(a.buffer_view)] : nullptr;
}

}  // namespace obscura::gltf_validation
