#pragma once
// The golden frames: one table of small frames that together run every pipeline, every AO method
// and SSDO, the ray-traced reference, tiled and clustered light culling, supersampling, BLEND, a
// scene far from the origin, the built-in scenes and every shared one, the command line's default
// path (the fused resolve), every option that changes bits and both SIMD paths; and a 64-bit XXH3 hash
// of the raw bytes of every live plane of each. The committed values (tests/golden/frames.txt)
// pin the exact bits across machines and commits: test_golden recomputes them, golden_generate
// (`make golden`) rewrites them. test_threads uses the same plane list to compare thread counts.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "core/cpu_features.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "scene/scene.h"

namespace obscura::golden {
struct GoldenFrame {
    std::string name;   // unique, no spaces
    std::string scene;  // "builtin:..." or a path under ../shared ("scenes/Duck/glTF-Binary/Duck.glb")
    FrameSettings settings;
    dvec3 offset{0.0};                   // added to every position, light and camera (far from the origin)
    std::vector<uint32_t> blend;         // materials switched to BLEND at opacity 0.5
    // Non-empty: the frame `obscura render SCENE FLAGS...` renders, these being the flags.
    // `settings` holds what parse_render_command made of them and `effects` what they leave to
    // the scene's extras and defaults (the AO method, samples, radius, ambient), which
    // golden_settings() resolves once the scene is loaded, as the command does.
    std::vector<std::string> command;
    EffectOverrides effects;
    std::optional<SimdPath> simd;  // forced for this frame's render, the path before restored after
    // The frame this one changes one setting of: the setting must move some plane's bits, or, where
    // it is another route to the same frame (`same_bits`: a SIMD path, forward-zprepass against
    // deferred), none; test_golden checks either on the committed hashes.
    std::string over;
    bool same_bits = false;
    bool shared() const { return scene.rfind("builtin:", 0) != 0; }
    // One line holding everything that defines the frame rendered with `s` (golden_settings()),
    // stored beside its hashes so a changed definition is told apart from a changed renderer.
    std::string describe(const FrameSettings& s) const;
};

const std::vector<GoldenFrame>& golden_frames();

// The frame's scene: loaded (from shared_dir when frame.shared()), then offset and blended.
Scene load_golden_scene(const GoldenFrame& frame, const std::string& shared_dir);
// The settings the frame renders with: `settings`, with a command frame's effects resolved
// against the scene (apps/obscura.cpp's frame_settings).
FrameSettings golden_settings(const GoldenFrame& frame, const Scene& scene);
// Why the frame cannot render on this machine ("" where it can): its forced SIMD path is missing,
// "the AVX-512 path cannot run here: this CPU lacks avx512f ...".
std::string golden_unavailable_reason(const GoldenFrame& frame);
// frame.render() on the frame's forced SIMD path, if any (Error where it cannot run here).
void render_golden(const GoldenFrame& golden, Frame& frame);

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
GoldenRecord hash_frame(const GoldenFrame& frame, const Frame& rendered);  // described with rendered.settings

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
