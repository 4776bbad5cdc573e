// Percent-encoding (RFC 3986 section 2.1), base64 (RFC 4648, standard and URL-safe alphabets) and
// data: URIs (RFC 2397): what the validator checks and the normaliser re-encodes, decoded once.
#include "scene/data_uri.h"

#include <array>
#include <cctype>

namespace obscura {
namespace {
int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}
}  // namespace

bool percent_decode(std::string_view s, std::string& out) {
    out.clear();
    for (size_t i = 0; i < s.size(); ++i) {
        if (s[i] != '%') { out += s[i]; continue; }
        if (i + 2 >= s.size()) return false;  // an escape needs two hex digits
        const int hi = hex_value(s[i + 1]), lo = hex_value(s[i + 2]);
        if (hi < 0 || lo < 0) return false;
        out += char(hi * 16 + lo);
        i += 2;
    }
    return true;
}

bool base64_decode(std::string_view s, std::vector<uint8_t>& out) {
    // Standard and URL-safe alphabets; 64 marks padding, 255 anything else.
    static const auto table = [] {
        std::array<uint8_t, 256> t{};
        t.fill(255);
        const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        for (int i = 0; i < 64; ++i) t[uint8_t(alphabet[i])] = uint8_t(i);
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

std::optional<DataUri> parse_data_uri(std::string_view uri, std::string& why) {
    const std::string_view body = uri.substr(5);
    const size_t comma = body.find(',');
    if (comma == std::string_view::npos) { why = "Expecting ','"; return std::nullopt; }
    const std::string_view header = body.substr(0, comma);
    DataUri result;
    bool base64 = false;
    size_t start = 0;
    bool first = true;
    while (true) {
        const size_t semi = header.find(';', start);
        const std::string_view part = header.substr(start, semi == std::string_view::npos ? std::string_view::npos : semi - start);
        if (first) {
            if (!part.empty()) {
                const size_t slash = part.find('/');
                if (slash == std::string_view::npos || slash == 0 || slash + 1 == part.size()) {
                    why = "Invalid media type";
                    return std::nullopt;
                }
                result.media_type = std::string(part);
                for (char& c : result.media_type) c = char(std::tolower((unsigned char)c));
            }
            first = false;
        } else if (semi == std::string_view::npos && part == "base64") {
            base64 = true;
        } else {
            const size_t eq = part.find('=');
            if (eq == std::string_view::npos || eq == 0) { why = "Expecting '='"; return std::nullopt; }
        }
        if (semi == std::string_view::npos) break;
        start = semi + 1;
    }
    const std::string_view data = body.substr(comma + 1);
    if (base64) {
        if (!base64_decode(data, result.bytes)) { why = "Invalid base64 data"; return std::nullopt; }
    } else {
        std::string decoded;
        if (!percent_decode(data, decoded)) { why = "Invalid URL encoding"; return std::nullopt; }
        result.bytes.assign(decoded.begin(), decoded.end());
    }
    return result;
}

}  // namespace obscura
