// libFuzzer target for the OBJ loader (tinyobjloader and Obscura's checks around it): the input is
// an OBJ file, optionally followed by a line "#---mtl---" and the material library it may name as
// `mtllib input.mtl`. It must load into a consistent scene or be refused with obscura::Error.
#include <cstdint>
#include <cstdio>
#include <string>

#include "core/error.h"
#include "fuzz_support.h"
#include "scene/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string input(reinterpret_cast<const char*>(data), size);
    const std::string separator = "#---mtl---\n";
    const size_t split = input.find(separator);
    const std::string obj = input.substr(0, split);
    const std::string mtl = split == std::string::npos ? std::string() : input.substr(split + separator.size());
    const std::string dir = obscura::fuzz::work_dir();
    obscura::fuzz::write_file(dir + "/input.obj", obj.data(), obj.size());
    obscura::fuzz::write_file(dir + "/input.mtl", mtl.data(), mtl.size());
    try {
        obscura::Scene scene = obscura::load_obj(dir + "/input.obj");
        scene.validate();
    } catch (const obscura::Error&) {
    }
    std::remove((dir + "/input.obj").c_str());
    std::remove((dir + "/input.mtl").c_str());
    return 0;
}
