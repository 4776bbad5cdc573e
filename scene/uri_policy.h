#pragma once
// Which files a scene may make Obscura read, and how they are read. A scene file names other files
// (glTF buffer and image URIs, an OBJ's mtllib); without a policy a URI of "/dev/zero", a FIFO or
// "../../secret" would read forever, block, or read outside the scene. So:
//   - a relative reference resolves against the scene file's folder and must stay inside it (after
//     following symlinks); ".." that leaves it and absolute paths outside it are refused unless
//     external URIs are allowed (`--allow-external-uris`);
//   - each file is opened once and what was opened is checked: its path as the kernel names the
//     descriptor (inside the folder) and fstat on it (only regular files are read; opened
//     non-blocking, so a FIFO, a device or a folder is refused before any read can wait);
//   - a read never goes past a cap: a buffer's declared byteLength, kMaxImageFileBytes for images,
//     kMaxSceneFileBytes for the scene file itself.
// The glTF validator, the tinygltf loader (through its FsCallbacks) and the OBJ loader all read
// through read_scene_resource / read_scene_file.
#include <cstdint>
#include <string>
#include <vector>

namespace obscura {

// The largest scene file (.gltf, .glb, .obj) and the largest external file a scene may name: 2 GiB,
// where tinygltf's int sizes end.
constexpr uint64_t kMaxSceneFileBytes = uint64_t(1) << 31;
// The largest image file a scene may name (a 16k x 16k RGBA PNG compresses to well under this).
constexpr uint64_t kMaxImageFileBytes = uint64_t(1) << 28;

// The process-wide setting behind `--allow-external-uris` (off by default): when on, URIs may name
// files outside the scene's folder (absolute paths, ".."). The regular-file and size rules still hold.
void set_allow_external_uris(bool allow);
bool allow_external_uris();

// Resolves a percent-decoded relative URI reference against the folder of scene_file. On success
// returns true and sets path; otherwise sets why (e.g. "is outside the scene's folder ...").
bool resolve_scene_uri(const std::string& scene_file, const std::string& decoded_uri, std::string& path, std::string& why);

struct FileRead {
    bool ok = false;
    uint64_t file_size = 0;  // the file's full size (when it is a regular file)
    std::string why;         // when !ok: "is a FIFO, not a regular file", "does not exist", ...
};
// Reads at most max_bytes of the regular file at path into out (the whole file when it is shorter).
// Refuses, before reading anything, anything but a regular file and a file above `refuse_above` bytes.
FileRead read_regular_file(const std::string& path, uint64_t max_bytes, uint64_t refuse_above, std::vector<uint8_t>& out);

// resolve_scene_uri, then read_regular_file of the descriptor opened once: unless external URIs
// are allowed, the opened file's own path (/proc/self/fd/N, after every symlink) must lie inside the
// scene's folder, so a link swapped between the path's check and the open is refused. why names
// neither the scene nor the URI (callers do).
FileRead read_scene_resource(const std::string& scene_file, const std::string& decoded_uri, uint64_t max_bytes,
                             uint64_t refuse_above, std::vector<uint8_t>& out);

// Tests only: a function called with the resolved path after its check, just before the open (the
// moment a swapped symlink would race the check); null for none.
void set_before_scene_resource_open(void (*hook)(const std::string& path));

// Throws Error("<path>: ...") unless path is a regular file no larger than kMaxSceneFileBytes. Does
// not block on a FIFO.
void require_regular_scene_file(const std::string& path);
}  // namespace obscura
