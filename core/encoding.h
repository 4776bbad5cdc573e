#pragma once
// The byte and colour encodings more than one stage reads or writes, each written once: base64
// (RFC 4648), little-endian 32-bit words, and the sRGB transfer function (IEC 61966-2-1).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace obscura {
// Base64 with the standard alphabet and '=' padding.
std::string base64_encode(const uint8_t* bytes, size_t size);
inline std::string base64_encode(const std::vector<uint8_t>& bytes) { return base64_encode(bytes.data(), bytes.size()); }
// Base64 in the standard or the URL-safe alphabet, '=' padding; false on a character outside
// them, data after padding or a bad padding length.
bool base64_decode(std::string_view s, std::vector<uint8_t>& out);

inline uint32_t read_u32le(const uint8_t* p) { return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24; }
inline void append_u32le(std::vector<uint8_t>& out, uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t((v >> (8 * i)) & 0xFF));
}

// sRGB-encoded value in [0, 1] to linear (IEC 61966-2-1 section 5.2), in double.
double srgb_decode(double v);
// Linear value in [0, 1] to sRGB-encoded (the inverse, section 5.3), in float.
float srgb_encode(float linear);
}  // namespace obscura
