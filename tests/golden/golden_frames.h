#pragma once
// The golden frames: one table of small frames that together run every pipeline, every AO method
// and SSDO, the ray-traced reference, tiled and clustered light culling, supersampling, BLEND, a
// scene far from the origin, the built-in scenes and the shared real ones; and a 64-bit XXH3 hash
// of the raw bytes of every live plane of each. The committed values (tests/golden/frames.txt)
// pin the exact bits across machines and commits: test_golden recomputes them, golden_generate
// (`make golden`) rewrites them. test_threads uses the same plane list to compare thread counts.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura::golden {
struct GoldenFrame {
    std::string name;   // unique, no spaces
    std::string scene;  // "builtin:..." or a path under ../shared ("scenes/Duck/glTF-Binary/Duck.glb")
    FrameSettings settings;
    dvec3 offset{0.0};                   // added to every position, light and camera (far from the origin)
    std::vector<uint32_t> blend;         // materials switched to BLEND at opacity 0.5
    bool shared() const { return scene.rfind("builtin:", 0) != 0; }
    // One line holding everything that defines the frame, stored beside its hashes so a changed
    // definition is told apart from a changed renderer.
    std::string describe() const;
};

const std::vector<GoldenFrame>& golden_frames();

// The frame's scene: loaded (from shared_dir when frame.shared()), then offset and blended.
Scene load_golden_scene(const GoldenFrame& frame, const std::string& shared_dir);

// One plane of a rendered frame as raw bytes.
struct PlaneBytes {
    std::string name;
    const void* data = nullptr;
    size_t bytes = 0;
    int width = 0, height = 0;
};
// Every non-empty plane of the frame, in a fixed order: the visibility buffer, every G-buffer
// channel component, the AO planes, direct light, SSDO's planes, the light lists, beauty.
std::vector<PlaneBytes> live_planes(const Frame& frame);

uint64_t xxh3_64(const void* data, size_t bytes);

struct PlaneHash {
    std::string plane;
    std::string size;  // "WxH"
    uint64_t hash = 0;
};
struct GoldenRecord {
    std::string name, description;
    std::vector<PlaneHash> planes;
};
GoldenRecord hash_frame(const GoldenFrame& frame, const Frame& rendered);

// frames.txt: '#' comment lines, then per frame
//   frame NAME
//     settings DESCRIPTION
//     PLANE WxH HASH          (16 hex digits, one line per plane)
void write_golden(std::ostream& out, const std::vector<GoldenRecord>& records, const std::string& header);
std::vector<GoldenRecord> read_golden(const std::string& path);  // Error naming the file and line

// What differs between the committed record and the recomputed one, one message per plane that
// moved, appeared or went away (and one if the definition changed); empty when they agree.
std::vector<std::string> compare_records(const GoldenRecord& expected, const GoldenRecord& actual);
}  // namespace obscura::golden
