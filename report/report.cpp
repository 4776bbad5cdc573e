// stats.json, the plan text, the output files and the memory check of a frame (report.h).
#include "report/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/cpu_features.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/image_io.h"
#include "frame/ao_warnings.h"
#include "inspect/inspector.h"
#include "scene/scene.h"

namespace obscura {

uint64_t available_memory_bytes() {
    if (const char* limit = std::getenv("OBSCURA_MEMORY_LIMIT")) {
        char* end = nullptr;
        unsigned long long v = std::strtoull(limit, &end, 10);
        if (end != limit && *end == '\0') return uint64_t(v);
    }
    std::ifstream f("/proc/meminfo");
    std::string key;
    uint64_t kb = 0;
    std::string unit;
    while (f >> key >> kb >> unit)
        if (key == "MemAvailable:") return kb * 1024;
    return uint64_t(sysconf(_SC_PHYS_PAGES)) * uint64_t(sysconf(_SC_PAGE_SIZE));
}

void check_memory(const Frame& frame) {
    uint64_t need = frame.total_bytes() + uint64_t(frame.render_width()) * uint64_t(frame.render_height()) * 4;  // + fragment counts
    uint64_t have = available_memory_bytes();
    if (need > have / 10 * 9)
        throw Error("--size " + std::to_string(frame.settings.width) + "x" + std::to_string(frame.settings.height) +
                    (frame.settings.ssaa > 1 ? " with --ssaa " + std::to_string(frame.settings.ssaa) : std::string()) + " needs " +
                    std::to_string(need) + " bytes (" + std::to_string(need >> 20) + " MiB) of buffers, but only " +
                    std::to_string(have >> 20) + " MiB of memory is available");
}

namespace {
nlohmann::json counter_json(const Counter& c) {
    if (c.has_real) return c.value();
    return c.integer;
}
}  // namespace

// Only with --ao-guard-band: without it the line is as it always was. Before render() (`plan`) the
// band has no size yet; after it, the band used when there was one (stats.json has it either way).
static std::string ao_guard_band_text(const Frame& frame) {
    const int g = frame.settings.ao.guard_band;
    if (g == 0) return "";
    const std::string& ignored = frame.ao_plan().guard_band_ignored;
    if (!ignored.empty()) return ", guard band ignored (" + ignored + ")";
    std::string t = ", guard band " + (g == kAoGuardBandAuto ? std::string("auto") : std::to_string(g) + " px");
    if (frame.ao_guard_band() > 0) t += " (used: " + std::to_string(frame.ao_guard_band()) + " px)";
    return t;
}

std::string ao_radius_line(const Frame& frame) {
    const AoSettings& ao = frame.settings.ao;
    char radius[32];
    std::snprintf(radius, sizeof radius, "%g", double(ao.radius));
    return std::string("AO: ") + ao_method_name(ao.method) + ", " + std::to_string(ao.samples) + " samples, radius " + radius +
           " (" + frame.settings.ao_radius_source + ")" + ao_guard_band_text(frame) + ", " +
           ao_resolution_name(ao.resolution) + " resolution";
}

nlohmann::json frame_stats(const Frame& frame, int threads, double render_ms) {
    const FrameSettings& s = frame.settings;
    nlohmann::json j;
    j["scene"] = frame.scene.name;
    j["width"] = s.width;
    j["height"] = s.height;
    j["threads"] = threads;
    j["simd"] = simd_path_name(simd_path());  // the lane width the dispatched kernels ran (core/cpu_features.h)
    j["triangles"] = frame.scene.triangle_count();
    j["lights"] = frame.lights.size();
    j["gbuffer_bytes"] = frame.gbuffer_bytes();
    j["pipeline"] = pipeline_name(s.pipeline);
    j["gbuffer_format"] = gbuffer_format_name(s.gbuffer_format);
    j["light_culling"] = light_culling_name(s.light_culling);
    j["ssaa"] = s.ssaa;
    j["render_width"] = frame.render_width();
    j["render_height"] = frame.render_height();
    j["frame_bytes"] = frame.total_bytes();
    j["ao"] = {{"method", ao_method_name(s.ao.method)}, {"samples", s.ao.samples}, {"radius", s.ao.radius}};
    j["ao_radius"] = s.ao.radius;
    j["ao_radius_source"] = s.ao_radius_source;
    if (s.ao.guard_band != 0) j["ao"]["guard_band"] = frame.ao_guard_band();  // pixels used (render size); absent without the flag
    j["warnings"] = ao_warnings(frame);
    j["render_ms"] = render_ms;
    j["passes"] = nlohmann::json::array();
    for (const PassStats& p : frame.graph.stats()) {
        nlohmann::json pj = {{"name", p.name}, {"ms", p.ms}};
        for (const auto& [k, v] : p.counters) pj[k] = counter_json(v);
        j["passes"].push_back(pj);
    }
    j["culled_passes"] = nlohmann::json::array();
    for (const PassReport& r : frame.graph.pass_reports())
        if (!r.live) j["culled_passes"].push_back({{"name", r.name}, {"reason", r.reason}});
    j["channels"] = nlohmann::json::array();
    for (const ResourceReport& r : frame.graph.resource_reports())
        if (r.live && !r.imported) j["channels"].push_back({{"name", r.name}, {"type", r.type}, {"bytes_per_pixel", r.bytes_per_pixel}});
    return j;
}

std::string plan_text(const Frame& frame) {
    const FrameSettings& s = frame.settings;
    std::ostringstream o;
    o << "scene " << frame.scene.name << ": " << frame.scene.triangle_count() << " triangles, " << frame.scene.materials.size()
      << " materials, " << frame.lights.size() << " lights, " << s.width << "x" << s.height << "\n";
    o << ao_radius_line(frame) << "\n";
    o << "G-buffer format: " << gbuffer_format_name(s.gbuffer_format)
      << (s.gbuffer_format == GBufferFormat::Compact ? " (N.oct 4, albedo.srgb8 4, specular.srgb8 4 with shininess in its 4th byte; Z float)" : " (float channels)")
      << "\n\n";
    o << frame.graph.to_text(s.width, s.height);
    o << "\nG-buffer (live channels and AO planes): " << frame.gbuffer_bytes() << " bytes (" << (frame.gbuffer_bytes() >> 20)
      << " MiB); all live per-pixel resources: " << frame.total_bytes() << " bytes\n";
    o << "\nRules:\n";
    for (const std::string& r : frame_rules()) o << "  - " << r << "\n";
    return o.str();
}

void write_frame_files(const std::string& dir, const Frame& frame, const nlohmann::json& stats, bool buffers, bool inspect) {
    ensure_output_dir(dir);
    const int w = frame.settings.width, h = frame.settings.height;
    write_exr(dir + "/beauty.exr", w, h,
              {{"R", ExrType::Float, frame.beauty[0].data.data()},
               {"G", ExrType::Float, frame.beauty[1].data.data()},
               {"B", ExrType::Float, frame.beauty[2].data.data()}});
    std::vector<uint8_t> png(size_t(w) * h * 3);
    for (size_t i = 0; i < size_t(w) * h; ++i)
        for (int k = 0; k < 3; ++k) png[3 * i + k] = uint8_t(std::lround(tonemap_to_display(frame.beauty[k].data[i]) * 255.0f));
    write_png(dir + "/beauty.png", w, h, 3, png);
    if (buffers) {
        std::vector<ExtraPlane> extra = frame.extra_planes();
        write_gbuffer_exr(dir + "/buffers.exr", frame.gb, extra);
        write_gbuffer_pngs(dir, frame.gb, extra);
    }
    write_text_file(dir + "/stats.json", stats.dump(2) + "\n");
    if (inspect) write_inspector(dir, frame, stats);
}
}  // namespace obscura
