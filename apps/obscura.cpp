// The obscura command line: `obscura render`, `obscura plan`.
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/args.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/timer.h"
#include "frame/frame.h"
#include "profile.h"
#include "report/report.h"
#include "scene/scene.h"
#include "scene/uri_policy.h"
#include "study/study.h"

namespace obscura {
namespace {
constexpr int kMaxDimension = 16384;

const char* kMainHelp = R"(obscura: a CPU software deferred renderer that shows its insides

Usage:
  obscura render SCENE [flags]   render one frame: beauty.exr, beauty.png, stats.json (and buffers.exr)
  obscura plan SCENE [flags]     print the frame graph without rendering: passes, channels, bytes
  obscura profile SCENE [flags]  forward vs deferred: frame time against light count and depth complexity
  obscura study [SCENE] [flags]  every AO method and sample count: error against a ray-traced reference vs time
  obscura --help | obscura COMMAND --help

SCENE is a .gltf, .glb or .obj file, or builtin:NAME[?key=value&...]. The files a scene names (glTF
buffer and image URIs, an OBJ's mtllib) must be regular files inside the scene file's folder; every
command takes --allow-external-uris to let them name files elsewhere (absolute paths, '..').
Exit status: 0 success, 1 bad command line, 2 bad input or output (the message names the file).
)";

std::string render_help() {
    std::string names;
    for (const std::string& n : builtin_names()) names += "    builtin:" + n + "\n";
    std::string buffers;
    for (const BufferInfo& b : buffer_names()) {
        std::string exr;
        for (const std::string& e : b.exr_names) exr += (exr.empty() ? "" : " ") + e;
        char line[512];
        std::snprintf(line, sizeof line, "    %-14s %-40s %s\n", b.name.c_str(), exr.c_str(), b.description.c_str());
        buffers += line;
    }
    return std::string(R"(Usage: obscura render SCENE [flags]     (obscura plan SCENE takes the same flags, plus --dot FILE)

Image:
  --size WxH            image size in pixels (default 1280x720; at most 16384 per side)
  --camera N            the scene's camera N (default: its first camera, else one framing the scene)

Input:
  --allow-external-uris let the scene's URIs name files outside its folder (absolute paths, '..');
                        they must still be regular files (never a FIFO or a device)

Output:
  --out DIR             output folder (default out/); always beauty.exr, beauty.png, stats.json
  --buffers [LIST]      also write buffers.exr and a PNG per channel; LIST is comma-separated
                        buffer names, or all (the default when LIST is omitted)
  --inspect             also write index.html: every plane, pass and pixel value in a browser
  --check-finite        after every pass, fail naming the pass and pixel of any NaN or Inf
  --quiet               no progress or table on stderr

Ambient occlusion:
  --ao METHOD           none (default), crytek, hemisphere, hbao, gtao, ssdo, raytraced
  --ao-samples N        samples per pixel (default 16)
  --ao-radius R         distance limit d of the AO integral, world units (default 0.5)

Lighting:
  --ambient L           ambient light L_a, grey (default: the scene's; glTF/OBJ 0.15)
  --no-default-light    do not add a key light to scenes without lights

Pipeline:
  --pipeline NAME       deferred (default), forward (shade at the depth test, overdraw costs shading),
                        forward-zprepass (depth pre-pass, then shade exactly the visible fragments)
  --lights N            add N point lights placed in the scene bounds (seeded; finite range)
  --light-culling MODE  none (default), tiled (16x16 tiles, depth bounds), clustered (tiles x depth slices)
  --ssaa K              render K x K samples per pixel and box-filter them (default 1)
  --pixel X,Y           print every pass's inputs and outputs at pixel (X, Y)

Frame graph:
  --no-cull             run every pass and allocate every channel (for comparison with the plan)

Execution:
  --threads N           worker threads (default: all cores); results are identical for any N

Buffers (--buffers names, buffers.exr channels):
)") + buffers + "\nBuilt-in scenes:\n" + names;
}

struct Options {
    std::string command, scene;
    FrameSettings frame;
    int threads = 0;
    std::string out = "out";
    bool write_buffers = false;
    bool inspect = false;
    bool quiet = false;
    std::string dot;
    GivenSettings given;  // AO settings given as flags (they win over the scene's extras)
    int pixel_x = -1, pixel_y = -1;  // --pixel
};

bool is_buffer_list(const std::string& v) {
    bool any = false;
    for (const std::string& item : split_list(v)) {
        any = true;
        if (item == "all") continue;
        bool known = std::any_of(buffer_names().begin(), buffer_names().end(), [&](const BufferInfo& b) { return b.name == item; });
        if (!known) return false;
    }
    return any;
}

Options parse(const std::vector<std::string>& args) {
    Options o;
    if (args.empty()) throw UsageError("no command (try obscura --help)");
    o.command = args[0];
    if (o.command == "--help" || o.command == "-h" || o.command == "help") {
        std::cout << kMainHelp;
        std::exit(0);
    }
    if (o.command != "render" && o.command != "plan") throw UsageError("unknown command '" + o.command + "' (commands: render, plan, study, profile)");
    ArgReader r(std::vector<std::string>(args.begin() + 1, args.end()));
    while (r.next()) {
        const std::string a = r.name();
        auto next = [&] { return r.value(); };
        if (a == "--help" || a == "-h") {
            std::cout << render_help();
            std::exit(0);
        } else if (a == "--size") {
            parse_size(a, next(), kMaxDimension, o.frame.width, o.frame.height);
        } else if (a == "--threads") {
            o.threads = parse_int(a, next(), 1, 1024);
        } else if (a == "--out") {
            o.out = next();
        } else if (a == "--buffers") {
            o.write_buffers = true;
            // The list is optional: `--buffers` alone, or followed by the scene, means all.
            const std::string* list = r.optional_value(is_buffer_list);
            const std::string value = list && !list->empty() ? *list : "all";
            for (const std::string& item : split_list(value)) o.frame.buffers.push_back(item);
        } else if (a == "--camera") {
            o.frame.camera = parse_int(a, next(), 0, 1 << 20);
        } else if (a == "--ao") {
            // A bad method name is a bad command line (exit 1), like --pipeline's below.
            const std::string v = next();
            try {
                o.frame.ao.method = parse_ao_method(v);
            } catch (const Error& e) {
                throw UsageError(std::string("--ao: ") + e.what());
            }
            o.given.ao = true;
        } else if (a == "--ao-samples") {
            o.frame.ao.samples = parse_int(a, next(), 1, 65536);
            o.given.ao_samples = true;
        } else if (a == "--ao-radius") {
            o.frame.ao.radius = parse_float(a, next(), 0.0f, 1e30f);
            o.given.ao_radius = true;
        } else if (a == "--ambient") {
            o.frame.ambient = vec3(parse_float(a, next(), 0.0f, 1e30f));
        } else if (a == "--no-default-light") {
            o.frame.default_light = false;
        } else if (a == "--pipeline" || a == "--light-culling") {
            std::string v = next();
            try {
                if (a == "--pipeline") o.frame.pipeline = parse_pipeline(v);
                else o.frame.light_culling = parse_light_culling(v);
            } catch (const Error& e) {
                throw UsageError(e.what());
            }
        } else if (a == "--lights") {
            o.frame.extra_lights = parse_int(a, next(), 0, 65536);
        } else if (a == "--ssaa") {
            o.frame.ssaa = parse_int(a, next(), 1, 16);
        } else if (a == "--pixel") {
            std::string v = next();
            size_t c = v.find(',');
            if (c == std::string::npos) throw UsageError("--pixel: expected X,Y, got '" + v + "'");
            o.pixel_x = parse_int("--pixel", v.substr(0, c), 0, kMaxDimension - 1);
            o.pixel_y = parse_int("--pixel", v.substr(c + 1), 0, kMaxDimension - 1);
        } else if (a == "--no-cull") {
            o.frame.no_cull = true;
        } else if (a == "--inspect") {
            o.inspect = true;
        } else if (a == "--check-finite") {
            o.frame.check_finite = true;
        } else if (a == "--quiet" || a == "-q") {
            o.quiet = true;
        } else if (a == "--dot" && o.command == "plan") {
            o.dot = next();
        } else if (a.rfind("-", 0) == 0 && a.size() > 1) {
            throw UsageError("unknown flag '" + a + "' (see obscura " + o.command + " --help)");
        } else if (o.scene.empty()) {
            o.scene = a;
        } else {
            throw UsageError("more than one scene given ('" + o.scene + "' and '" + a + "')");
        }
    }
    if (o.scene.empty()) throw UsageError(o.command + " needs a SCENE (a .gltf/.glb/.obj file or builtin:NAME)");
    return o;
}

void print_table(const std::vector<PassStats>& stats, double total_ms) {
    std::fprintf(stderr, "%-20s %10s  %s\n", "pass", "ms", "counters");
    for (const PassStats& p : stats) {
        std::string counters;
        for (const auto& [k, v] : p.counters) {
            char buf[96];
            if (v.has_real) std::snprintf(buf, sizeof buf, "%s=%.4g ", k.c_str(), v.value());
            else std::snprintf(buf, sizeof buf, "%s=%llu ", k.c_str(), (unsigned long long)v.integer);
            counters += buf;
        }
        std::fprintf(stderr, "%-20s %10.2f  %s\n", p.name.c_str(), p.ms, counters.c_str());
    }
    std::fprintf(stderr, "%-20s %10.2f\n", "total", total_ms);
}

int run_plan(Options& o, const Scene& scene) {
    Frame frame(scene, o.frame);
    std::cout << plan_text(frame);
    if (!o.dot.empty()) write_text_file(o.dot, frame.graph.to_dot());
    return 0;
}

int run_render(Options& o, const Scene& scene, int threads) {
    ensure_output_dir(o.out);
    Stopwatch clock;
    Frame frame(scene, o.frame);
    check_memory(frame);
    if (!o.quiet)
        std::fprintf(stderr, "obscura: rendering %s, %zu triangles, %dx%d on %d threads...\n", scene.name.c_str(),
                     scene.triangle_count(), o.frame.width, o.frame.height, threads);
    if (!o.quiet) {
        // Progress: the pass about to run, on one line rewritten in place on a terminal, one line
        // per pass otherwise (so CI logs stay readable).
        const bool tty = isatty(2) && !std::getenv("CI");
        frame.graph.set_pass_start_callback([tty, &clock](const std::string& pass, int i, int n) {
            if (tty) std::fprintf(stderr, "\r\033[K  [%d/%d] %s (%.1f s)", i + 1, n, pass.c_str(), clock.ms() / 1000.0);
            else std::fprintf(stderr, "  [%d/%d] %s\n", i + 1, n, pass.c_str());
            std::fflush(stderr);
        });
    }
    if (o.pixel_x >= 0 && (o.pixel_x >= o.frame.width || o.pixel_y >= o.frame.height))
        throw UsageError("--pixel " + std::to_string(o.pixel_x) + "," + std::to_string(o.pixel_y) + " is outside the " +
                         std::to_string(o.frame.width) + "x" + std::to_string(o.frame.height) + " image");
    frame.render();
    double render_ms = clock.ms();
    if (o.pixel_x >= 0) std::cout << frame.inspect_pixel(o.pixel_x, o.pixel_y);
    if (!o.quiet && isatty(2) && !std::getenv("CI")) std::fprintf(stderr, "\r\033[K");
    const nlohmann::json stats = frame_stats(frame, threads, render_ms);
    write_frame_files(o.out, frame, stats, o.write_buffers, o.inspect);

    if (!o.quiet) {
        print_table(frame.graph.stats(), render_ms);
        std::fprintf(stderr, "obscura: wrote %s/beauty.exr, beauty.png%s, stats.json%s\n", o.out.c_str(),
                     o.write_buffers ? ", buffers.exr and a PNG per buffer" : "", o.inspect ? ", index.html" : "");
    }
    return 0;
}

// obscura study: its flags and work live in study/; bad flags exit 1 like the other commands.
int run_study_command(const std::vector<std::string>& args) {
    StudyCommand c = parse_study_command(args);
    if (c.help) {
        std::cout << study_help();
        return 0;
    }
    int threads = c.threads > 0 ? c.threads : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    Scene scene = load_scene(c.scene);
    run_study(scene, c.settings);
    return 0;
}

int run(int argc, char** argv) {
    install_interrupt_cleanup();
    std::vector<std::string> args(argv + 1, argv + argc);
    // Every command reads a scene, so every command takes it (scene/uri_policy.h).
    if (take_common_switch(args, "--allow-external-uris")) set_allow_external_uris(true);
    if (!args.empty() && args[0] == "profile") return run_profile_command({args.begin() + 1, args.end()});
    if (!args.empty() && args[0] == "study") return run_study_command({args.begin() + 1, args.end()});
    Options o = parse(args);
    int threads = o.threads > 0 ? o.threads : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    Scene scene = load_scene(o.scene);
    apply_scene_extras(scene, o.frame, o.given);
    if (o.command == "plan") return run_plan(o, scene);
    return run_render(o, scene, threads);
}
}  // namespace
}  // namespace obscura

int main(int argc, char** argv) {
    try {
        return obscura::run(argc, argv);
    } catch (const obscura::UsageError& e) {
        std::fprintf(stderr, "obscura: error: %s\n", e.what());
        return 1;
    } catch (const obscura::Error& e) {
        std::fprintf(stderr, "obscura: error: %s\n", e.what());
        return 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "obscura: error: out of memory\n");
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "obscura: error: %s\n", e.what());
        return 2;
    }
}
