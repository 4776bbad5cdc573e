// Percent-encoding (RFC 3986 section 2.1) and data: URIs (RFC 2397, their base64 through
// core/encoding.h): what the validator checks and the normaliser re-encodes, decoded once.
#include "scene/data_uri.h"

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
