#pragma once
// A structural glTF 2.0 validator, so the scene loader can refuse a broken file with one clear
// message instead of crashing or rendering garbage. It follows the rules (and the issue codes) of
// the Khronos glTF-Validator for everything that makes a file invalid; it reports errors only,
// never warnings or hints, so a file the Khronos tool merely warns about is accepted.
//
// Checked: the GLB container (header, chunk layout, alignment), the JSON syntax and the schema
// properties (types, required members, ranges, enums that make data unreadable), references
// between objects, extension declarations and their allowed locations, buffer / bufferView /
// accessor byte ranges and alignment, data URIs (base64, media type), external resources (present,
// long enough), image headers (PNG / JPEG / WebP / KTX2 magic), the node hierarchy (loops, multiple
// parents, scene roots), skins, animations, cameras, and accessor contents where buffer data is
// available (min/max, non-finite floats, index bounds, unit normals, animation times...).
//
// It never throws on bad input and never reads out of bounds: every loop over accessor data is
// bounded by the accessor count and the bytes actually present.
//
// The implementation is in scene/gltf/ (its internal header, gltf/validator.h, says what lives where).
#include <string>
#include <vector>

namespace obscura {

struct GltfIssue {
    std::string code;     // a Khronos glTF-Validator code, e.g. "UNRESOLVED_REFERENCE"
    std::string pointer;  // JSON pointer to the offending value, e.g. "/meshes/0/primitives/0/indices"; "" for the container
    std::string message;  // human-readable explanation
};

// Validates a glTF file on disk (.gltf JSON or .glb binary container). External buffers and images
// are resolved relative to the file's folder and read as scene/uri_policy.h says (inside the folder
// unless allow_external_uris(), regular files only, a buffer no further than its byteLength, an
// image's first MiB); a URI that may not be read is an IO_ERROR. Returns the errors found (empty = valid).
std::vector<GltfIssue> validate_gltf_file(const std::string& path);

// Throws obscura::Error("<path>: <message> at <pointer> [<CODE>]") for the first error, noting how
// many more there are, if validate_gltf_file finds any.
void require_valid_gltf(const std::string& path);

}  // namespace obscura
