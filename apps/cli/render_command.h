#pragma once
// The command line of `obscura render SCENE [flags]` and `obscura plan SCENE [flags]`; the flags
// themselves, their help and their Python keywords are one table, render_options.h.
#include <string>
#include <vector>

#include "apps/cli/checks.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"

namespace obscura {
struct RenderCommand {
    std::string command;  // "render" or "plan"
    CommonOptions common;  // scene, --out (default out/), --size (into frame as well), --threads, --quiet, --help
    FrameSettings frame;   // every flag but the effects below
    EffectOverrides effects;  // --ao, --ao-samples, --ao-radius, --ambient: they win over the scene's extras
    bool write_buffers = false;
    bool inspect = false;
    std::string dot;                 // plan --dot FILE
    int pixel_x = -1, pixel_y = -1;  // --pixel X,Y
    bool target_error_given = false, max_samples_given = false;  // check_adaptive_ao's inputs
};
// The command before any flag: the settings structs' defaults, --out out/ (render_options.h
// reads each flag into it).
RenderCommand default_render_command(const std::string& command);
// args: everything after the command word. UsageError on a bad command line.
RenderCommand parse_render_command(const std::string& command, const std::vector<std::string>& args);
std::string render_help();
}  // namespace obscura
