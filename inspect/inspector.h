#pragma once
// The inspector page: `obscura render --inspect` writes DIR/index.html, one self-contained page
// (no network, no server) with the beauty image, every G-buffer channel and AO plane the frame
// produced, the passes (times, counters, culled and why) and the channels' bytes. The page
// carries the exact 32-bit values of every plane (delta + byte-shuffle + deflate, base64), so
// hovering shows the stored float or integer; the browser inflates them (DecompressionStream).
// Where the planes would not fit the budget, every s-th pixel in x and y is carried instead (values
// still exact at those pixels) and the page says so.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace obscura {
class Frame;

struct InspectorOptions {
    uint64_t budget_bytes = 24ull << 20;  // encoded plane data; the page adds ~40 KB of HTML/JS/JSON
    uint64_t probe_above_pixels = 4ull << 20;  // larger frames: size estimated from a sparse probe first
    int zlib_level = 1;                   // fastest; 6 is ~11% smaller at 1280x720 for twice the time
};

// The data the page embeds: meta, stats, pass and resource reports, groups, encoded planes.
nlohmann::json inspector_data(const Frame& frame, const nlohmann::json& stats, const InspectorOptions& options = {});
// The whole page for that data.
std::string inspector_html(const nlohmann::json& data);
// The page's decoder in C++ (for tests): one plane's "data" back to its n 32-bit words.
std::vector<uint32_t> decode_plane(const std::string& data, size_t n);
// Writes dir/index.html whole (core/file_io.h).
void write_inspector(const std::string& dir, const Frame& frame, const nlohmann::json& stats, const InspectorOptions& options = {});
}  // namespace obscura
