// libFuzzer target for the scene loader: any bytes, as a .gltf, .glb or .obj file, must either
// load or be refused with obscura::Error; a crash, leak, sanitizer report, hang or any other
// exception is a finding. Built as fuzz_scene_loader with OBSCURA_FUZZ=ON (the asan-clang preset)
// and run by `make fuzz` (tests/fuzz/run.sh); its kept corpus (tests/fuzz/corpus/scene_loader,
// minimised by libFuzzer's -merge from the small files of ../shared/scenes) and regressions are
// replayed by the FuzzReplay.scene_loader ctest in every build.
//
// The input goes through load_scene on a file in a private temporary folder, exactly as the
// command line reads a scene (the validator, tinygltf and tinyobjloader all read from disk), so
// relative references to buffers and images resolve into that empty folder. The kind is chosen
// from the content as load_scene itself would for an unknown extension: the GLB magic, else a
// JSON object, else OBJ text.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <unistd.h>

#include "core/error.h"
#include "fuzz_support.h"
#include "scene/scene.h"

namespace {
using obscura::fuzz::work_dir;  // fuzz_support.h: one private temporary folder per process

const char* extension_for(const uint8_t* data, size_t size) {
    if (size >= 4 && std::memcmp(data, "glTF", 4) == 0) return ".glb";
    for (size_t i = 0; i < size; ++i) {
        if (data[i] == ' ' || data[i] == '\t' || data[i] == '\r' || data[i] == '\n') continue;
        return data[i] == '{' ? ".gltf" : ".obj";
    }
    return ".obj";
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string path = work_dir() + "/input" + extension_for(data, size);
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
    try {
        obscura::Scene scene = obscura::load_scene(path);
        // Whatever loads must be a consistent scene (load_scene validates; check it held).
        scene.validate();
    } catch (const obscura::Error&) {
        // A clear refusal: fine.
    }
    std::remove(path.c_str());
    return 0;
}
