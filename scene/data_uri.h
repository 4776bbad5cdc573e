#pragma once
// The decoders for URIs in glTF files, shared by the validator (scene/gltf/), which checks
// them, and the normaliser (gltf_normalise.cpp), which re-encodes data: URIs for tinygltf.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/encoding.h"  // base64_decode

namespace obscura {
// Percent-decodes (RFC 3986 2.1); false on a malformed escape.
bool percent_decode(std::string_view s, std::string& out);

struct DataUri {
    std::string media_type;  // lower-cased "type/subtype"; "" when omitted
    std::vector<uint8_t> bytes;
};
// Parses "data:[<mediatype>][;name=value]*[;base64],<data>" (RFC 2397); nullopt and a reason if malformed.
std::optional<DataUri> parse_data_uri(std::string_view uri, std::string& why);
}  // namespace obscura
