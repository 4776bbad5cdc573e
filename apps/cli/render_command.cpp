// The command line of `obscura render` and `obscura plan` (render_command.h): the options are
// render_options.h's table; here, the reading loop and the rest of --help.
#include "apps/cli/render_command.h"

#include <algorithm>
#include <cstdio>

#include "apps/cli/render_options.h"
#include "scene/scene.h"

namespace obscura {
namespace {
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
}  // namespace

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
    return "Usage: obscura render SCENE [flags]     (obscura plan SCENE takes the same flags, plus --dot FILE)\n\n" +
           render_options_help() +
           "\nThe scene's glTF extras {\"obscura\": {\"ao\", \"ao_radius\", \"ao_samples\", \"ambient\"}} set what these\n"
           "flags do not.\n\nBuffers (--buffers names, buffers.exr channels):\n" +
           buffers + "\nBuilt-in scenes:\n" + names;
}

RenderCommand default_render_command(const std::string& command) {
    RenderCommand o;
    o.command = command;
    o.common.out = "out";
    o.common.width = o.frame.width;
    o.common.height = o.frame.height;
    return o;
}

RenderCommand parse_render_command(const std::string& command, const std::vector<std::string>& args) {
    RenderCommand o = default_render_command(command);
    ArgReader r(args);
    while (!o.common.help && r.next()) {
        const RenderOption* option = find_render_option_by_flag(r.name());
        if (option && option->kind == OptionKind::Switch) {
            if (r.has_inline_value()) throw UsageError(option->flag + " takes no value");
            option->apply(o, "");
        } else if (option && option->kind == OptionKind::BufferList) {
            // The list is optional: `--buffers` alone, or followed by the scene, means all.
            const std::string* list = r.optional_value(is_buffer_list);
            option->apply(o, list ? *list : "");
        } else if (option) {
            option->apply(o, r.value());
        } else if (r.is("--dot") && command == "plan") {
            o.dot = r.value();
        } else {
            read_common(r, o.common, command);
        }
    }
    if (o.common.help) return o;
    if (o.common.scene.empty()) throw UsageError(command + " needs a SCENE (a .gltf/.glb/.obj file or builtin:NAME)");
    finish_render_command(o);
    return o;
}
}  // namespace obscura
