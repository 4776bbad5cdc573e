// The command line of `obscura render` and `obscura plan` (render_command.h).
#include "apps/cli/render_command.h"

#include <algorithm>
#include <cstdio>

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
  --ao METHOD           none (default), crytek, hemisphere, hbao, gtao, ssdo, raytraced, hybrid
  --ao-samples N        samples per pixel, 1..1024 (raytraced: 1..65536; default 16; hybrid: gtao's)
  --ao-hybrid-rays N    hybrid: rays per low-confidence pixel, 1..65536 (default 64)
  --ao-radius R         distance limit d of the AO integral, world units, > 0 (default: the
                        scene's extras, else 5% of its bounding-sphere radius)
  --ao-layers 1|2       depth layers the screen-space methods read (default 1); 2 adds the deep
                        G-buffer's second layer, planes Z2 and N2 (not with --pipeline forward)
  --ao-layer-separation D
                        minimum view-depth gap from layer 1 to layer 2, world units, > 0
                        (default: a quarter of the AO radius)
  --ao-thickness T      occluder thickness assumed behind every depth-buffer surface, world
                        units, > 0 (default: off, surfaces infinitely thick)
  --ao-guard-band G     auto, or PIXELS 0..256 (default 0: none): rasterise Z and N G pixels beyond
                        each edge so screen-space AO sees occluders just off screen (ignored
                        by raytraced and hybrid, whose rays see them)
  --ao-target-error E   with --ao raytraced: adaptive, 32 rays per pixel at a time (4 independently
                        scrambled sequences) until the standard error is <= E (--ao-samples is then
                        the minimum); writes the AO.rays buffer
  --ao-max-samples N    the adaptive mode's cap on rays per pixel, 32..65536 (default 1024)
  --ao-resolution RES   full (default), half or quarter: screen-space AO on planes 2 or 4 times
                        smaller per side, upsampled with depth and normals (ignored by raytraced)

Lighting:
  --ambient L           ambient light L_a, grey (default: the scene's; glTF/OBJ 0.15)
  --no-default-light    do not add a key light to scenes without lights

Pipeline:
  --pipeline NAME       deferred (default), forward (shade at the depth test, overdraw costs shading),
                        forward-zprepass (depth pre-pass, then shade exactly the visible fragments)
  --lights N            add N point lights placed in the scene bounds, 0..65536 (seeded; finite range)
  --light-culling MODE  none (default), tiled (16x16 tiles, depth bounds), clustered (tiles x depth slices)
  --ssaa K              render K x K samples per pixel and box-filter them, 1..16 (default 1)
  --gbuffer-format F    full (default: 32-bit float channels, the inspected values exact) or compact
                        (octahedral 2x16-bit N, 8-bit sRGB albedo and specular, 8-bit log shininess;
                        Z stays float; --pipeline deferred only)
  --pixel X,Y           print every pass's inputs and outputs at pixel (X, Y)

Frame graph:
  --no-cull             run every pass and allocate every channel (for comparison with the plan)

Execution:
  --threads N           worker threads (default: all cores); results are identical for any N

The scene's glTF extras {"obscura": {"ao", "ao_radius", "ao_samples", "ambient"}} set what these
flags do not.

Buffers (--buffers names, buffers.exr channels):
)") + buffers + "\nBuilt-in scenes:\n" + names;
}

RenderCommand parse_render_command(const std::string& command, const std::vector<std::string>& args) {
    RenderCommand o;
    o.command = command;
    o.common.out = "out";
    o.common.width = o.frame.width;
    o.common.height = o.frame.height;
    ArgReader r(args);
    bool target_error_given = false, max_samples_given = false;
    while (!o.common.help && r.next()) {
        if (r.is("--buffers")) {
            o.write_buffers = true;
            // The list is optional: `--buffers` alone, or followed by the scene, means all.
            const std::string* list = r.optional_value(is_buffer_list);
            const std::string value = list && !list->empty() ? *list : "all";
            const std::vector<std::string> names = split_list(value);
            check_buffer_names(names);
            o.frame.buffers.insert(o.frame.buffers.end(), names.begin(), names.end());
        } else if (r.is("--camera")) {
            o.frame.camera = parse_setting(kCameraSetting, r.value());
        } else if (r.is("--ao")) {
            o.effects.ao = parse_ao_method_flag("--ao", r.value());
        } else if (r.is("--ao-samples")) {
            o.effects.ao_samples = parse_ao_samples(r.value());
        } else if (r.is("--ao-hybrid-rays")) {
            o.frame.ao.hybrid_rays = parse_setting(kAoHybridRaysSetting, r.value());
        } else if (r.is("--ao-resolution")) {
            o.frame.ao.resolution = parse_ao_resolution_flag(r.value());
        } else if (r.is("--ao-radius")) {
            o.effects.ao_radius = parse_ao_radius(r.value());
        } else if (r.is("--ao-layers")) {
            o.frame.ao.layers = parse_setting(kAoLayersSetting, r.value());
        } else if (r.is("--ao-layer-separation")) {
            o.frame.ao.layer_separation = parse_ao_length("--ao-layer-separation", r.value());
        } else if (r.is("--ao-thickness")) {
            o.frame.ao.thickness = parse_ao_length("--ao-thickness", r.value());
        } else if (r.is("--ao-guard-band")) {
            o.frame.ao.guard_band = parse_ao_guard_band(r.value());
        } else if (r.is("--ao-target-error")) {
            o.frame.ao.target_error = parse_ao_target_error(r.value());
            target_error_given = true;
        } else if (r.is("--ao-max-samples")) {
            o.frame.ao.max_samples = parse_setting(kAoMaxSamplesSetting, r.value());
            max_samples_given = true;
        } else if (r.is("--ambient")) {
            o.effects.ambient = vec3(parse_ambient(r.value()));
        } else if (r.is("--no-default-light")) {
            o.frame.default_light = false;
        } else if (r.is("--pipeline")) {
            o.frame.pipeline = parse_pipeline_flag(r.value());
        } else if (r.is("--light-culling")) {
            o.frame.light_culling = parse_light_culling_flag(r.value());
        } else if (r.is("--lights")) {
            o.frame.extra_lights = parse_setting(kLightsSetting, r.value());
        } else if (r.is("--gbuffer-format")) {
            o.frame.gbuffer_format = parse_gbuffer_format_flag(r.value());
        } else if (r.is("--ssaa")) {
            o.frame.ssaa = parse_setting(kSsaaSetting, r.value());
        } else if (r.is("--pixel")) {
            const std::string v = r.value();
            const size_t c = v.find(',');
            if (c == std::string::npos) throw UsageError("--pixel: expected X,Y, got '" + v + "'");
            o.pixel_x = parse_int("--pixel", v.substr(0, c), 0, kMaxImageSide - 1);
            o.pixel_y = parse_int("--pixel", v.substr(c + 1), 0, kMaxImageSide - 1);
        } else if (r.is("--no-cull")) {
            o.frame.no_cull = true;
        } else if (r.is("--inspect")) {
            o.inspect = true;
        } else if (r.is("--check-finite")) {
            o.frame.check_finite = true;
        } else if (r.is("--dot") && command == "plan") {
            o.dot = r.value();
        } else {
            read_common(r, o.common, command);
        }
    }
    o.frame.width = o.common.width;
    o.frame.height = o.common.height;
    if (o.common.help) return o;
    if (o.common.scene.empty()) throw UsageError(command + " needs a SCENE (a .gltf/.glb/.obj file or builtin:NAME)");
    check_ao_samples(o.effects.ao, o.effects.ao_samples);
    check_adaptive_ao(o.effects.ao, target_error_given, max_samples_given);
    check_gbuffer_format(o.frame.gbuffer_format, o.frame.pipeline);
    if (o.pixel_x >= 0 && (o.pixel_x >= o.frame.width || o.pixel_y >= o.frame.height))
        throw UsageError("--pixel " + std::to_string(o.pixel_x) + "," + std::to_string(o.pixel_y) + " is outside the " +
                         std::to_string(o.frame.width) + "x" + std::to_string(o.frame.height) + " image");
    return o;
}
}  // namespace obscura
