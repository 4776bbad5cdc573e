#pragma once
// What a rendered frame turns into, and the memory check before it: one implementation shared by
// `obscura render` / `obscura plan` (apps/obscura.cpp) and the Python module (python/), so both
// write the same files and refuse the same frames. (The scene's extras: frame/scene_effects.h.)
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "frame/frame.h"

namespace obscura {
// Memory the frame may use: MemAvailable, or OBSCURA_MEMORY_LIMIT (bytes) when set.
uint64_t available_memory_bytes();
// Error, before anything is allocated, when the frame's buffers would not fit in memory.
void check_memory(const Frame& frame);

// stats.json of a rendered frame: scene, sizes, pipeline, AO settings (and ao_radius with
// ao_radius_source: "flag", "scene extras" or "default"), render_ms, every pass's time and
// counters, the culled passes, the live channels and the AO warnings (frame/ao_warnings.h).
nlohmann::json frame_stats(const Frame& frame, int threads, double render_ms);

// "AO: gtao, 16 samples, radius 0.5 (default)": the AO settings and where the radius came from,
// for `obscura plan` and the end-of-run table of `obscura render`.
std::string ao_radius_line(const Frame& frame);

// What `obscura plan` prints: the scene line, the AO line, the graph, the bytes and the rules.
std::string plan_text(const Frame& frame);

// The files of `obscura render`: beauty.exr (linear) and beauty.png (tonemapped, sRGB) and
// stats.json; with `buffers`, buffers.exr and a PNG per channel; with `inspect`, index.html.
// The folder is created if needed.
void write_frame_files(const std::string& dir, const Frame& frame, const nlohmann::json& stats, bool buffers, bool inspect);
}  // namespace obscura
