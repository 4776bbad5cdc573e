// libFuzzer target for the `builtin:` scene names and their "?key=value&..." parameters: any text
// must parse or be refused with obscura::Error. Specs that parse are built (and validated) when
// they make at most 20,000 triangles, so the fuzzer spends its time on the parser, not on meshes.
#include <cstdint>
#include <string>

#include "core/error.h"
#include "fuzz_support.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string spec(reinterpret_cast<const char*>(data), size);
    try {
        const uint64_t triangles = obscura::builtin_triangle_estimate(spec);
        if (triangles <= 20000) {
            obscura::Scene scene = obscura::load_scene("builtin:" + spec);
            scene.validate();
            if (scene.triangle_count() > triangles)
                obscura::fuzz::finding("builtin:" + spec + " made " + std::to_string(scene.triangle_count()) +
                                       " triangles, estimated " + std::to_string(triangles));
        }
    } catch (const obscura::Error&) {
    }
    return 0;
}
