#include "scene/glb.h"

#include <algorithm>

#include "core/encoding.h"

namespace obscura {
GlbChunkRead read_glb_chunk(const uint8_t* bytes, size_t size, uint32_t declared_length, size_t at, GlbChunk& chunk) {
    const size_t end = std::min<size_t>(size, declared_length);
    if (at >= end) return GlbChunkRead::End;
    if (end - at < kGlbChunkHeaderBytes) return GlbChunkRead::HeaderCut;
    chunk.length = read_u32le(bytes + at);
    chunk.type = read_u32le(bytes + at + 4);
    chunk.offset = at + kGlbChunkHeaderBytes;
    if (uint64_t(chunk.offset) + chunk.length > declared_length) return GlbChunkRead::PastDeclaredLength;
    if (uint64_t(chunk.offset) + chunk.length > size) return GlbChunkRead::PastFileEnd;
    return GlbChunkRead::Ok;
}

GlbChunks glb_chunks(const uint8_t* bytes, size_t size) {
    GlbChunks out;
    if (size < kGlbHeaderBytes) return out;
    const uint32_t declared_length = read_u32le(bytes + 8);
    GlbChunk chunk;
    for (size_t at = kGlbHeaderBytes; read_glb_chunk(bytes, size, declared_length, at, chunk) == GlbChunkRead::Ok;
         at = chunk.offset + chunk.length) {
        if (chunk.type == kGlbJsonChunk && !out.json) out.json = chunk;
        if (chunk.type == kGlbBinChunk && !out.bin) out.bin = chunk;
    }
    return out;
}

std::vector<uint8_t> make_glb(std::string json_text, const std::vector<uint8_t>& bin) {
    while (json_text.size() % 4) json_text += ' ';
    std::vector<uint8_t> padded_bin = bin;
    while (padded_bin.size() % 4) padded_bin.push_back(0);
    const size_t total = kGlbHeaderBytes + kGlbChunkHeaderBytes + json_text.size() + (bin.empty() ? 0 : kGlbChunkHeaderBytes + padded_bin.size());
    std::vector<uint8_t> out;
    out.reserve(total);
    append_u32le(out, kGlbMagic);
    append_u32le(out, 2);
    append_u32le(out, uint32_t(total));
    append_u32le(out, uint32_t(json_text.size()));
    append_u32le(out, kGlbJsonChunk);
    out.insert(out.end(), json_text.begin(), json_text.end());
    if (!bin.empty()) {
        append_u32le(out, uint32_t(padded_bin.size()));
        append_u32le(out, kGlbBinChunk);
        out.insert(out.end(), padded_bin.begin(), padded_bin.end());
    }
    return out;
}
}  // namespace obscura
