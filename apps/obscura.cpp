// The obscura command line: dispatches `render`, `plan`, `study` and `profile`. Each reads its
// flags through apps/cli/ into a settings struct and runs the library that does the work. Exit
// status: 0 success, 1 bad command line (UsageError), 2 bad input or output (Error).
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "apps/cli/profile_command.h"
#include "apps/cli/render_command.h"
#include "apps/cli/render_options.h"
#include "apps/cli/study_command.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/timer.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
#include "profile/profile.h"
#include "report/report.h"
#include "scene/scene.h"
#include "scene/uri_policy.h"
#include "study/study.h"

namespace obscura {
namespace {
const char* kMainHelp = R"(obscura: a CPU software deferred renderer that shows its insides

Usage:
  obscura render SCENE [flags]   render one frame: beauty.exr, beauty.png, stats.json (and buffers.exr)
  obscura plan SCENE [flags]     print the frame graph without rendering: passes, channels, bytes
  obscura profile SCENE [flags]  forward vs deferred: frame time against light count and depth complexity
  obscura study [SCENE] [flags]  every AO method and sample count: error against a ray-traced reference vs time
  obscura options --markdown     print README.md's list of render's options (--readme FILE: rewrite it there)
  obscura --help | obscura COMMAND --help

SCENE is a .gltf, .glb or .obj file, or builtin:NAME[?key=value&...]. The files a scene names (glTF
buffer and image URIs, an OBJ's mtllib) must be regular files inside the scene file's folder; every
command takes --allow-external-uris to let them name files elsewhere (absolute paths, '..').
Exit status: 0 success, 1 bad command line, 2 bad input or output (the message names the file).
)";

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

// The frame's settings: the flags, with the effects they leave unset from the scene's extras.
FrameSettings frame_settings(const RenderCommand& o, const Scene& scene) {
    FrameSettings settings = o.frame;
    resolve_scene_effects(scene, o.effects).apply_to(settings);
    return settings;
}

int run_plan(const RenderCommand& o, const Scene& scene) {
    const FrameSettings settings = frame_settings(o, scene);
    Frame frame(scene, settings);
    std::cout << plan_text(frame);
    if (!o.dot.empty()) write_text_file(o.dot, frame.graph.to_dot());
    return 0;
}

int run_render(const RenderCommand& o, const Scene& scene, int threads) {
    const FrameSettings settings = frame_settings(o, scene);
    ensure_output_dir(o.common.out);
    Stopwatch clock;
    Frame frame(scene, settings);
    check_memory(frame);
    if (!o.common.quiet)
        std::fprintf(stderr, "obscura: rendering %s, %zu triangles, %dx%d on %d threads...\n", scene.name.c_str(),
                     scene.triangle_count(), o.frame.width, o.frame.height, threads);
    if (!o.common.quiet) {
        // Progress: the pass about to run, on one line rewritten in place on a terminal, one line
        // per pass otherwise (so CI logs stay readable).
        const bool tty = isatty(2) && !std::getenv("CI");
        frame.graph.set_pass_start_callback([tty, &clock](const std::string& pass, int i, int n) {
            if (tty) std::fprintf(stderr, "\r\033[K  [%d/%d] %s (%.1f s)", i + 1, n, pass.c_str(), clock.ms() / 1000.0);
            else std::fprintf(stderr, "  [%d/%d] %s\n", i + 1, n, pass.c_str());
            std::fflush(stderr);
        });
    }
    frame.render();
    double render_ms = clock.ms();
    if (o.pixel_x >= 0) std::cout << frame.inspect_pixel(o.pixel_x, o.pixel_y);
    if (!o.common.quiet && isatty(2) && !std::getenv("CI")) std::fprintf(stderr, "\r\033[K");
    const nlohmann::json stats = frame_stats(frame, threads, render_ms);
    write_frame_files(o.common.out, frame, stats, o.write_buffers, o.inspect);

    if (!o.common.quiet) {
        print_table(frame.graph.stats(), render_ms);
        std::fprintf(stderr, "%s\n", ao_radius_line(frame).c_str());
        std::fprintf(stderr, "obscura: wrote %s/beauty.exr, beauty.png%s, stats.json%s\n", o.common.out.c_str(),
                     o.write_buffers ? ", buffers.exr and a PNG per buffer" : "", o.inspect ? ", index.html" : "");
    }
    // Even with --quiet: the frame rendered, but its AO may be doing nothing.
    for (const nlohmann::json& w : stats["warnings"]) std::fprintf(stderr, "obscura: warning: %s\n", w.get<std::string>().c_str());
    return 0;
}

// `obscura options --markdown` prints README.md's option list (the option table, render_options.h);
// `obscura options --readme FILE` rewrites that list in FILE between its markers (make options).
int run_options(const std::vector<std::string>& args) {
    if (args.size() == 1 && args[0] == "--markdown") {
        std::cout << render_options_markdown();
        return 0;
    }
    if (args.size() != 2 || args[0] != "--readme") throw UsageError("options: expected --markdown or --readme FILE");
    std::ifstream in(args[1]);
    if (!in) throw Error(args[1] + ": cannot read it");
    std::stringstream doc;
    doc << in.rdbuf();
    std::string rewritten;
    try {
        rewritten = with_render_options_markdown(doc.str());
    } catch (const Error& e) {
        throw Error(args[1] + ": " + e.what());
    }
    write_text_file(args[1], rewritten);
    return 0;
}

// A subcommand, once its flags are read: its help, or its work with at most `threads` worker
// threads (0: all cores).
template <class Work>
int run_command(bool help, std::string (*help_text)(), int threads, Work work) {
    if (help) {
        std::cout << help_text();
        return 0;
    }
    threads = threads > 0 ? threads : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    return work(threads);
}

int run(int argc, char** argv) {
    install_interrupt_cleanup();
    std::vector<std::string> args(argv + 1, argv + argc);
    // Every command reads a scene, so every command takes it (scene/uri_policy.h).
    if (take_common_switch(args, "--allow-external-uris")) set_allow_external_uris(true);
    if (args.empty()) throw UsageError("no command (try obscura --help)");
    const std::string command = args[0];
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (command == "--help" || command == "-h" || command == "help") {
        std::cout << kMainHelp;
        return 0;
    }
    if (command == "render" || command == "plan") {
        const RenderCommand o = parse_render_command(command, rest);
        return run_command(o.common.help, render_help, o.common.threads, [&](int threads) {
            const Scene scene = load_scene(o.common.scene);
            return command == "plan" ? run_plan(o, scene) : run_render(o, scene, threads);
        });
    }
    if (command == "options") return run_options(rest);
    if (command == "study") {
        const StudyCommand c = parse_study_command(rest);
        return run_command(c.help, study_help, c.threads, [&](int) {
            run_study_command(c);
            return 0;
        });
    }
    if (command == "profile") {
        const ProfileCommand c = parse_profile_command(rest);
        return run_command(c.help, profile_help, c.threads, [&](int) {
            run_profile(c.settings);
            return 0;
        });
    }
    throw UsageError("unknown command '" + command + "' (commands: render, plan, study, profile, options)");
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
