#pragma once
// EXR and PNG files through OpenImageIO, always written whole or not at all (file_io.h).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace obscura {
enum class ExrType { Float, Uint };
struct ExrChannel {
    std::string name;        // OpenEXR channel name, e.g. "N.X"
    ExrType type = ExrType::Float;
    const void* data = nullptr;  // width*height values of float or uint32_t
};
void write_exr(const std::string& path, int width, int height, const std::vector<ExrChannel>& channels,
               const std::map<std::string, std::string>& attributes = {});
// 8-bit PNG, `channels` interleaved values per pixel (1, 3 or 4).
void write_png(const std::string& path, int width, int height, int channels, const std::vector<uint8_t>& pixels);

struct ExrImage {
    int width = 0, height = 0;
    std::map<std::string, std::vector<float>> channels;  // every channel as float, looked up by name
};
ExrImage read_exr(const std::string& path);
}  // namespace obscura
