#pragma once
// The glTF document as tinygltf 2.7 can load it. A file the validator accepts (gltf_validator.h,
// the Khronos validator's errors) may still hold constructs the spec allows and tinygltf 2.7
// refuses; normalise_gltf rewrites exactly those, so that every valid file loads. What it rewrites
// is listed in ARCHITECTURE.md ("Loading glTF") and in gltf_normalise.cpp.
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace obscura {

struct NormalisedGltf {
    bool changed = false;              // false: hand tinygltf the file as it is
    bool binary = false;               // the file is a GLB
    std::string json;                  // the rewritten JSON text (when changed)
    std::vector<unsigned char> bin;    // the GLB's BIN chunk, if any (when changed)
    std::vector<std::string> warnings; // what was skipped, one line each (without the file name)
};

// The document tinygltf should parse, from the bytes of `path` (already accepted by
// require_valid_gltf; read through the URI policy by the loader). Throws Error naming the file only where a rewrite would be unbounded (an index accessor
// without data larger than 256 MiB).
NormalisedGltf normalise_gltf(const std::string& path, const std::vector<unsigned char>& bytes);

// Rewrites every number written with a zero fractional part (1.0) as an integer, outside "extras":
// JSON has one number type, the glTF schema's "integer" accepts 1.0 (the Khronos validator reports
// only a non-zero fractional part), and tinygltf 2.7 reads only integer tokens where it expects an
// integer. -0.0 stays a float (it is 0 as an integer, but -0 as a factor). Returns whether
// anything changed.
bool integral_numbers_to_integers(nlohmann::json& value);

}  // namespace obscura
