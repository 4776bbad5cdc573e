// normalise_gltf: the rewrites that let tinygltf 2.7 load every file the validator accepts.
// Each rewrite keeps the meaning the glTF 2.0 spec gives the file:
//
//  1. A number written 1.0 where an integer is expected becomes 1 (integral_numbers_to_integers).
//  2. An accessor whose `type` is not one of glTF's seven (the Khronos validator only warns,
//     VALUE_NOT_IN_LIST) becomes SCALAR with a warning; no valid mesh or animation can read it.
//  3. A buffer whose bytes obscura cannot have (no `uri` in a .gltf, or beside the BIN chunk of a
//     GLB; a URI with a scheme such as http:) becomes a 1-byte data buffer with a warning; what
//     reads it is skipped with a warning: a primitive whose POSITION or indices lie in it, any
//     other attribute that does, an image stored in it.
//  4. A data: URI tinygltf does not decode (not base64, or a media type or parameter outside its
//     fixed list) is decoded here and re-encoded as base64 application/octet-stream (buffers) or
//     base64 with its own image type (png, jpeg) or application/octet-stream (other images).
//  5. An accessor without a bufferView (all zeros, glTF 2.0 section 3.6.2.1) used as a mesh's
//     indices, which tinygltf refuses, gets a zero-filled buffer and bufferView appended.
//  6. Bytes after a GLB's declared length are dropped with a warning.
#include "scene/gltf_normalise.h"

#include "scene/data_uri.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "core/encoding.h"
#include "core/error.h"
#include "scene/glb.h"

namespace obscura {
namespace {

using json = nlohmann::json;

constexpr size_t kMaxZeroBytes = size_t(256) << 20;  // rewrite 5 expands at most this much


bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

// The exact data: URI headers tinygltf 2.7 decodes (DecodeDataURI).
bool tinygltf_decodes(const std::string& uri) {
    for (const char* h : {"data:application/octet-stream;base64,", "data:image/jpeg;base64,", "data:image/png;base64,",
                          "data:image/bmp;base64,", "data:image/gif;base64,", "data:text/plain;base64,",
                          "data:application/gltf-buffer;base64,"})
        if (starts_with(uri, h)) return uri.size() > std::strlen(h);  // tinygltf also refuses an empty payload
    return false;
}

// A data: URI as base64 with a header tinygltf decodes (rewrite 4); `image` picks the media type.
std::string reencoded_data_uri(const std::string& uri, bool image) {
    std::string why;
    const std::optional<DataUri> data = parse_data_uri(uri, why);
    if (!data) return uri;  // the validator accepted it, so this does not happen; hand it over as it is
    std::string mime = "application/octet-stream";
    if (image && (data->media_type == "image/png" || data->media_type == "image/jpeg")) mime = data->media_type;
    return "data:" + mime + ";base64," + base64_encode(data->bytes);
}

// RFC 3986: a URI with a scheme ("http:", "file:") other than data: names nothing on disk.
bool has_non_data_scheme(const std::string& uri) {
    const size_t colon = uri.find(':');
    if (colon == std::string::npos || colon == 0) return false;
    if (!std::isalpha(static_cast<unsigned char>(uri[0]))) return false;
    for (size_t i = 1; i < colon; ++i) {
        const char c = uri[i];
        if (!std::isalnum(static_cast<unsigned char>(c)) && c != '+' && c != '-' && c != '.') return false;
    }
    return uri.compare(0, colon, "data") != 0;
}

// Every integer value of a member named `key` anywhere outside "extras".
void collect_members(const json& v, const char* key, std::set<int64_t>& out) {
    if (v.is_object()) {
        for (auto it = v.begin(); it != v.end(); ++it) {
            if (it.key() == "extras") continue;
            if (it.key() == key && it->is_number_integer()) out.insert(it->get<int64_t>());
            collect_members(*it, key, out);
        }
    } else if (v.is_array()) {
        for (const json& e : v) collect_members(e, key, out);
    }
}

// Rewrite 3: which buffers something reads through a bufferView (or names directly, as
// EXT_meshopt_compression does).
std::set<int64_t> buffers_read(const json& root) {
    std::set<int64_t> views, buffers;
    collect_members(root, "bufferView", views);
    const json* bv = root.contains("bufferViews") && root["bufferViews"].is_array() ? &root["bufferViews"] : nullptr;
    for (int64_t v : views)
        if (bv && v >= 0 && size_t(v) < bv->size() && (*bv)[size_t(v)].contains("buffer") && (*bv)[size_t(v)]["buffer"].is_number_integer())
            buffers.insert((*bv)[size_t(v)]["buffer"].get<int64_t>());
    for (auto it = root.begin(); it != root.end(); ++it)
        if (it.key() != "bufferViews" && it.key() != "extras") collect_members(*it, "buffer", buffers);
    return buffers;
}

struct Rewriter {
    const std::string& path;
    json& root;
    bool binary;
    bool has_bin;
    NormalisedGltf& out;
    std::set<int64_t> absent;  // buffers that something reads but whose bytes obscura cannot have

    void integers() {
        if (integral_numbers_to_integers(root)) out.changed = true;
    }

    void accessor_types() {
        if (!root.contains("accessors") || !root["accessors"].is_array()) return;
        static const std::set<std::string> types = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
        json& accessors = root["accessors"];
        for (size_t i = 0; i < accessors.size(); ++i) {
            json& a = accessors[i];
            if (!a.is_object() || !a.contains("type") || !a["type"].is_string() || types.count(a["type"].get<std::string>())) continue;
            out.warnings.push_back("/accessors/" + std::to_string(i) + ": type '" + a["type"].get<std::string>() +
                                   "' is not a glTF accessor type; nothing can read the accessor, which is ignored");
            a["type"] = "SCALAR";
            out.changed = true;
        }
    }

    void buffers() {
        if (!root.contains("buffers") || !root["buffers"].is_array()) return;
        const std::set<int64_t> read = buffers_read(root);
        json& buffers = root["buffers"];
        for (size_t i = 0; i < buffers.size(); ++i) {
            json& b = buffers[i];
            if (!b.is_object()) continue;
            const bool has_uri = b.contains("uri") && b["uri"].is_string();
            const std::string uri = has_uri ? b["uri"].get<std::string>() : std::string();
            const std::string where = "/buffers/" + std::to_string(i);
            std::string missing;
            if (!has_uri && !(binary && i == 0 && has_bin))
                missing = binary ? "has no uri and is not the GLB's BIN chunk" : "has no uri (a .gltf file has no BIN chunk)";
            else if (has_uri && has_non_data_scheme(uri))
                missing = "has the URI '" + uri.substr(0, 80) + "', and obscura reads only local files and data: URIs";
            if (!missing.empty()) {
                if (read.count(int64_t(i))) {
                    absent.insert(int64_t(i));
                    out.warnings.push_back(where + " " + missing + "; what reads it is skipped");
                } else {
                    out.warnings.push_back(where + " " + missing + "; nothing reads it, so it is ignored");
                }
                b["uri"] = "data:application/octet-stream;base64,AA==";
                b["byteLength"] = 1;
                out.changed = true;
            } else if (has_uri && starts_with(uri, "data:") && !tinygltf_decodes(uri)) {
                b["uri"] = reencoded_data_uri(uri, false);
                out.changed = true;
            }
        }
    }

    void image_uris() {
        if (!root.contains("images") || !root["images"].is_array()) return;
        for (json& im : root["images"]) {
            if (!im.is_object() || !im.contains("uri") || !im["uri"].is_string()) continue;
            const std::string uri = im["uri"].get<std::string>();
            if (starts_with(uri, "data:") && !tinygltf_decodes(uri)) {
                im["uri"] = reencoded_data_uri(uri, true);
                out.changed = true;
            }
        }
    }

    // The accessors whose data (or sparse data) lies in an absent buffer.
    std::set<int64_t> absent_accessors() const {
        std::set<int64_t> out_set;
        if (absent.empty() || !root.contains("accessors") || !root["accessors"].is_array()) return out_set;
        const json* views = root.contains("bufferViews") && root["bufferViews"].is_array() ? &root["bufferViews"] : nullptr;
        auto view_absent = [&](const json& holder) {
            if (!views || !holder.is_object() || !holder.contains("bufferView") || !holder["bufferView"].is_number_integer()) return false;
            const int64_t v = holder["bufferView"].get<int64_t>();
            if (v < 0 || size_t(v) >= views->size()) return false;
            const json& bv = (*views)[size_t(v)];
            return bv.contains("buffer") && bv["buffer"].is_number_integer() && absent.count(bv["buffer"].get<int64_t>()) > 0;
        };
        const json& accessors = root["accessors"];
        for (size_t i = 0; i < accessors.size(); ++i) {
            const json& a = accessors[i];
            bool gone = view_absent(a);
            if (a.is_object() && a.contains("sparse") && a["sparse"].is_object()) {
                const json& sp = a["sparse"];
                if (sp.contains("indices")) gone |= view_absent(sp["indices"]);
                if (sp.contains("values")) gone |= view_absent(sp["values"]);
            }
            if (gone) out_set.insert(int64_t(i));
        }
        return out_set;
    }

    // Rewrite 3, for a buffer something reads: a primitive whose POSITION or indices have no data
    // is skipped, another attribute without data is dropped (NORMAL is then generated), and an
    // image stored in such a buffer is skipped (materials render without it).
    void skip_absent_data() {
        const std::set<int64_t> gone = absent_accessors();
        if (root.contains("meshes") && root["meshes"].is_array() && !gone.empty()) {
            json& meshes = root["meshes"];
            for (size_t m = 0; m < meshes.size(); ++m) {
                if (!meshes[m].is_object() || !meshes[m].contains("primitives") || !meshes[m]["primitives"].is_array()) continue;
                json kept = json::array();
                json& prims = meshes[m]["primitives"];
                for (size_t p = 0; p < prims.size(); ++p) {
                    json prim = prims[p];
                    const std::string where = "/meshes/" + std::to_string(m) + "/primitives/" + std::to_string(p);
                    auto reads_gone = [&](const json& v) { return v.is_number_integer() && gone.count(v.get<int64_t>()) > 0; };
                    bool skip = prim.contains("indices") && reads_gone(prim["indices"]);
                    if (prim.contains("attributes") && prim["attributes"].is_object()) {
                        json& attrs = prim["attributes"];
                        if (attrs.contains("POSITION") && reads_gone(attrs["POSITION"])) skip = true;
                        for (auto it = attrs.begin(); it != attrs.end();) {
                            if (!skip && reads_gone(*it)) {
                                out.warnings.push_back(where + ": attribute " + it.key() + " has no data; it is ignored");
                                it = attrs.erase(it);
                            } else {
                                ++it;
                            }
                        }
                    }
                    if (skip) {
                        out.warnings.push_back(where + ": its positions or indices have no data; the primitive is skipped");
                        continue;
                    }
                    kept.push_back(std::move(prim));
                }
                prims = std::move(kept);
            }
        }
        if (absent.empty() || !root.contains("images") || !root["images"].is_array()) return;
        const json* views = root.contains("bufferViews") && root["bufferViews"].is_array() ? &root["bufferViews"] : nullptr;
        json& images = root["images"];
        for (size_t i = 0; i < images.size(); ++i) {
            json& im = images[i];
            if (!views || !im.is_object() || !im.contains("bufferView") || !im["bufferView"].is_number_integer()) continue;
            const int64_t v = im["bufferView"].get<int64_t>();
            if (v < 0 || size_t(v) >= views->size()) continue;
            const json& bv = (*views)[size_t(v)];
            if (!bv.contains("buffer") || !bv["buffer"].is_number_integer() || !absent.count(bv["buffer"].get<int64_t>())) continue;
            // One byte no decoder knows: the loader's image callback then skips it with its warning.
            im.erase("bufferView");
            im.erase("mimeType");
            im["uri"] = "data:application/octet-stream;base64,AA==";
            out.warnings.push_back("/images/" + std::to_string(i) + " has no data; it is skipped");
        }
    }

    // Rewrite 5: one zero-filled buffer and bufferView shared by every index accessor without data.
    void index_accessors_without_view() {
        if (!root.contains("meshes") || !root["meshes"].is_array() || !root.contains("accessors") || !root["accessors"].is_array()) return;
        json& accessors = root["accessors"];
        std::set<size_t> need;
        for (const json& m : root["meshes"]) {
            if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array()) continue;
            for (const json& p : m["primitives"]) {
                if (!p.is_object() || !p.contains("indices") || !p["indices"].is_number_integer()) continue;
                const int64_t a = p["indices"].get<int64_t>();
                if (a >= 0 && size_t(a) < accessors.size() && accessors[size_t(a)].is_object() && !accessors[size_t(a)].contains("bufferView"))
                    need.insert(size_t(a));
            }
        }
        if (need.empty()) return;
        size_t bytes = 4;
        for (size_t a : need) {
            const json& acc = accessors[a];
            const int64_t count = acc.value("count", int64_t(0));
            const int64_t ct = acc.value("componentType", int64_t(5125));
            const int64_t size = ct == 5121 ? 1 : ct == 5123 ? 2 : 4;
            if (count < 0 || uint64_t(count) > kMaxZeroBytes / uint64_t(size))
                fail(path, "/accessors/" + std::to_string(a) + ": an index accessor without a bufferView of " + std::to_string(count) +
                               " elements is more than obscura expands (256 MiB)");
            bytes = std::max(bytes, size_t(count * size));
        }
        bytes = (bytes + 3) / 4 * 4;
        if (!root.contains("buffers")) root["buffers"] = json::array();
        if (!root.contains("bufferViews")) root["bufferViews"] = json::array();
        const size_t buffer = root["buffers"].size(), view = root["bufferViews"].size();
        root["buffers"].push_back({{"byteLength", bytes}, {"uri", "data:application/octet-stream;base64," + base64_encode(std::vector<unsigned char>(bytes, 0))}});
        root["bufferViews"].push_back({{"buffer", buffer}, {"byteLength", bytes}});
        for (size_t a : need) accessors[a]["bufferView"] = view;
        out.changed = true;
    }
};

}  // namespace

bool integral_numbers_to_integers(json& value) {
    bool changed = false;
    if (value.is_object()) {
        for (auto it = value.begin(); it != value.end(); ++it)
            if (it.key() != "extras") changed |= integral_numbers_to_integers(*it);
    } else if (value.is_array()) {
        for (json& e : value) changed |= integral_numbers_to_integers(e);
    } else if (value.is_number_float()) {
        const double d = value.get<double>();
        // |d| <= 2^53: every such integral double is an exact int64, so the value is unchanged.
        if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) <= 9007199254740992.0 && !(d == 0.0 && std::signbit(d))) {
            value = int64_t(d);
            changed = true;
        }
    }
    return changed;
}

NormalisedGltf normalise_gltf(const std::string& path, const std::vector<unsigned char>& bytes) {
    NormalisedGltf out;
    std::string json_text;
    bool has_bin = false;
    out.binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    if (out.binary) {
        // The validator accepted the container: header, JSON chunk first, at most one BIN chunk.
        if (bytes.size() < 20) fail(path, "GLB is shorter than its header");
        const size_t length = std::min<size_t>(read_u32le(bytes.data() + 8), bytes.size());
        if (bytes.size() > length) {
            out.warnings.push_back(std::to_string(bytes.size() - length) + " byte(s) after the GLB's declared length " + std::to_string(length) + " are ignored");
            out.changed = true;
        }
        const GlbChunks chunks = glb_chunks(bytes.data(), bytes.size());
        if (chunks.json) json_text.assign(bytes.begin() + long(chunks.json->offset), bytes.begin() + long(chunks.json->offset + chunks.json->length));
        if (chunks.bin) {
            out.bin.assign(bytes.begin() + long(chunks.bin->offset), bytes.begin() + long(chunks.bin->offset + chunks.bin->length));
            has_bin = true;
        }
    } else {
        json_text.assign(bytes.begin(), bytes.end());
    }
    json root;
    try {
        root = json::parse(json_text);
    } catch (const std::exception& e) {
        fail(path, std::string("JSON cannot be parsed: ") + e.what());
    }
    Rewriter rewriter{path, root, out.binary, has_bin, out, {}};
    try {
        rewriter.integers();
        rewriter.accessor_types();
        rewriter.buffers();
        rewriter.skip_absent_data();
        rewriter.image_uris();
        rewriter.index_accessors_without_view();
        if (out.changed) out.json = root.dump();
    } catch (const json::exception& e) {
        // The validator has checked every type read here; this is a second line of defence.
        fail(path, std::string("cannot be prepared for loading: ") + e.what());
    }
    return out;
}

}  // namespace obscura
