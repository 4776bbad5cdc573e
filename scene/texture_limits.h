#pragma once
// What a scene's images may cost. A PNG of a few hundred kilobytes can declare 16000x16000
// texels, which Obscura would keep as a 5.5 GB float mip chain (and decode through gigabytes
// first), so every image's size is read from its header before anything is decoded and checked
// against two limits: the side of one texture, and the bytes of all of a scene's textures.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace obscura {
constexpr uint32_t kMaxTextureSide = 16384;                 // texels per side of one image
constexpr uint64_t kMaxSceneTextureBytes = uint64_t(4) << 30;  // every texture's mip chain together
// kMaxSceneTextureBytes, or OBSCURA_TEXTURE_LIMIT (bytes) when set (a smaller machine's budget, or
// a larger one's); Error naming the variable when it is not a positive number.
uint64_t scene_texture_limit();

struct ImageSize { uint32_t width = 0, height = 0; };
// The size a PNG (its IHDR chunk) or JPEG (its first frame header, where stb_image reads it)
// declares; nullopt for any other format or a header that ends before it says.
std::optional<ImageSize> declared_image_size(const uint8_t* bytes, size_t size);
// The bytes make_texture keeps for a width x height image: one vec4 per texel of every mip level.
uint64_t texture_bytes(uint32_t width, uint32_t height);
// Adds a width x height texture to the `used` bytes of a scene's textures and returns "", or
// returns why it does not fit kMaxTextureSide or `limit` (naming `image` and the limit) and
// leaves `used` alone.
std::string reserve_texture_bytes(const std::string& image, uint32_t width, uint32_t height, uint64_t limit, uint64_t& used);
}  // namespace obscura
