#pragma once
// The GLB container (glTF 2.0 section 4.4): a 12-byte header (magic, version, total length),
// then chunks, each an 8-byte header (length, type) followed by its data. The one reader of its
// chunks, for the validator (which reports each way a chunk can be wrong), the normaliser and
// the loader (which read a container the validator has accepted), and the one writer.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace obscura {
constexpr uint32_t kGlbMagic = 0x46546C67u;      // "glTF"
constexpr uint32_t kGlbJsonChunk = 0x4E4F534Au;  // "JSON"
constexpr uint32_t kGlbBinChunk = 0x004E4942u;   // "BIN\0"
constexpr size_t kGlbHeaderBytes = 12, kGlbChunkHeaderBytes = 8;

// A chunk: its type and its data, bytes [offset, offset + length) of the file.
struct GlbChunk { uint32_t type = 0, length = 0; size_t offset = 0; };
enum class GlbChunkRead {
    Ok,
    End,                 // no chunk starts before the end of the file or of the declared length
    HeaderCut,           // fewer than 8 bytes left for the chunk's header
    PastDeclaredLength,  // the chunk's data ends after the length the GLB header declares
    PastFileEnd,         // ... or after the end of the file
};
// The chunk whose header starts at byte `at` of a GLB of `size` bytes that declares
// `declared_length` (its header's third word); `chunk` is filled unless End or HeaderCut.
GlbChunkRead read_glb_chunk(const uint8_t* bytes, size_t size, uint32_t declared_length, size_t at, GlbChunk& chunk);

// The first JSON and the first BIN chunk of a GLB, among the chunks before the first that does
// not fit in the file and its declared length.
struct GlbChunks { std::optional<GlbChunk> json, bin; };
GlbChunks glb_chunks(const uint8_t* bytes, size_t size);

// The GLB container around a JSON text and an optional BIN chunk (each padded to 4 bytes).
std::vector<uint8_t> make_glb(std::string json_text, const std::vector<uint8_t>& bin);
}  // namespace obscura
