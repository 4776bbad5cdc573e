#include "core/encoding.h"

#include <array>
#include <cmath>

namespace obscura {
namespace {
const char kBase64Alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
}  // namespace

std::string base64_encode(const uint8_t* bytes, size_t size) {
    std::string out;
    out.reserve((size + 2) / 3 * 4);
    for (size_t i = 0; i < size; i += 3) {
        uint32_t v = uint32_t(bytes[i]) << 16;
        if (i + 1 < size) v |= uint32_t(bytes[i + 1]) << 8;
        if (i + 2 < size) v |= bytes[i + 2];
        out += kBase64Alphabet[(v >> 18) & 63];
        out += kBase64Alphabet[(v >> 12) & 63];
        out += i + 1 < size ? kBase64Alphabet[(v >> 6) & 63] : '=';
        out += i + 2 < size ? kBase64Alphabet[v & 63] : '=';
    }
    return out;
}

bool base64_decode(std::string_view s, std::vector<uint8_t>& out) {
    // Standard and URL-safe alphabets; 64 marks padding, 255 anything else.
    static const auto table = [] {
        std::array<uint8_t, 256> t{};
        t.fill(255);
        for (int i = 0; i < 64; ++i) t[uint8_t(kBase64Alphabet[i])] = uint8_t(i);
        t[uint8_t('-')] = 62;
        t[uint8_t('_')] = 63;
        t[uint8_t('=')] = 64;
        return t;
    }();
    out.clear();
    out.reserve(s.size() / 4 * 3 + 3);
    uint32_t acc = 0;
    int bits = 0;
    size_t padding = 0;
    for (char c : s) {
        const uint8_t v = table[uint8_t(c)];
        if (v == 255) return false;
        if (v == 64) { ++padding; continue; }
        if (padding > 0) return false;  // data after padding
        acc = (acc << 6) | v;
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(uint8_t((acc >> bits) & 0xFF));
        }
    }
    if (padding > 2) return false;
    if (padding > 0 && (s.size() % 4) != 0) return false;
    return true;
}

double srgb_decode(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }

float srgb_encode(float c) { return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f; }
}  // namespace obscura
