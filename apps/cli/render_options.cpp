// The one table of render's options (render_options.h) and the texts made from it.
#include "apps/cli/render_options.h"

#include <algorithm>

#include "core/error.h"

namespace obscura {
namespace {
std::string num(long long v) { return std::to_string(v); }
std::string range_of(const IntRange& r) { return num(r.lo) + ".." + num(r.hi); }
std::string quoted(const std::string& s) { return "'" + s + "'"; }

// --pixel X,Y: two whole numbers inside the image (checked against its size in finish_render_command).
void apply_pixel(RenderCommand& c, const std::string& v) {
    const size_t comma = v.find(',');
    if (comma == std::string::npos) throw UsageError("--pixel: expected X,Y, got '" + v + "'");
    c.pixel_x = parse_int("--pixel", v.substr(0, comma), 0, kMaxImageSide - 1);
    c.pixel_y = parse_int("--pixel", v.substr(comma + 1), 0, kMaxImageSide - 1);
}
void apply_buffers(RenderCommand& c, const std::string& v) {
    c.write_buffers = true;
    const std::vector<std::string> names = split_list(v.empty() ? "all" : v);
    check_buffer_names(names);
    c.frame.buffers.insert(c.frame.buffers.end(), names.begin(), names.end());
}

// Each group's entries, in --help order. A default is read from the struct a library takes.
void add_image_and_output(std::vector<RenderOption>& t) {
    const FrameSettings fs;
    t.push_back({"--size", "size", "WxH", "Image", OptionKind::Size, std::nullopt, "1.." + num(kMaxImageSide) + " per side", "pixels",
                 num(fs.width) + "x" + num(fs.height), "(" + num(fs.width) + ", " + num(fs.height) + ")", {}, {},
                 "image size in pixels (default " + num(fs.width) + "x" + num(fs.height) + "; at most " + num(kMaxImageSide) + " per side)",
                 [](RenderCommand& c, const std::string& v) { parse_image_size(v, c.common.width, c.common.height); }});
    t.push_back({"--camera", "camera", "N", "Image", OptionKind::Int, kCameraSetting, range_of(kCameraSetting), "", "its first camera, else one framing the scene",
                 "None", {}, {}, "the scene's camera N, " + range_of(kCameraSetting) + " (default: its first camera, else one framing the scene)",
                 [](RenderCommand& c, const std::string& v) { c.frame.camera = parse_setting(kCameraSetting, v); }});
    // Taken by obscura.cpp before any subcommand reads its flags (every subcommand loads scenes);
    // in Python it is load_scene's keyword.
    t.push_back({"--allow-external-uris", "", "", "Input", OptionKind::Switch, std::nullopt, "", "", "off", "", {}, {},
                 "let the scene's URIs name files outside its folder (absolute paths, '..');\n"
                 "they must still be regular files (never a FIFO or a device)",
                 [](RenderCommand&, const std::string&) {}});
    t.push_back({"--out", "", "DIR", "Output", OptionKind::Text, std::nullopt, "", "", "out/", "", {}, {},
                 "output folder (default out/); always beauty.exr, beauty.png, stats.json",
                 [](RenderCommand& c, const std::string& v) { c.common.out = v; }});
    t.push_back({"--buffers", "buffers", "[LIST]", "Output", OptionKind::BufferList, std::nullopt, "", "",
                 "only what the beauty image needs", "None", {}, {},
                 "also write buffers.exr and a PNG per channel; LIST is comma-separated\n"
                 "buffer names, or all (the default when LIST is omitted)",
                 apply_buffers});
    t.push_back({"--inspect", "", "", "Output", OptionKind::Switch, std::nullopt, "", "", "off", "", {}, {},
                 "also write index.html: every plane, pass and pixel value in a browser",
                 [](RenderCommand& c, const std::string&) { c.inspect = true; }});
    t.push_back({"--check-finite", "check_finite", "", "Output", OptionKind::Switch, std::nullopt, "", "", "off", "False", {}, {},
                 "after every pass, fail naming the pass and pixel of any NaN or Inf",
                 [](RenderCommand& c, const std::string&) { c.frame.check_finite = true; }});
    t.push_back({"--quiet", "", "", "Output", OptionKind::Switch, std::nullopt, "", "", "off", "", {}, {},
                 "no progress or table on stderr", [](RenderCommand& c, const std::string&) { c.common.quiet = true; }});
}

void add_ao(std::vector<RenderOption>& t) {
    const AoSettings ao;
    std::vector<std::string> methods;
    std::string method_list;
    for (AoMethod m : kAoMethods) {
        methods.push_back(ao_method_name(m));
        method_list += std::string(method_list.empty() ? "" : ", ") + ao_method_name(m) + (m == ao.method ? " (default)" : "");
    }
    t.push_back({"--ao", "ao", "METHOD", "Ambient occlusion", OptionKind::Choice, std::nullopt, "", "",
                 std::string("the scene's extras, else ") + ao_method_name(ao.method), "None", methods, {}, method_list,
                 [](RenderCommand& c, const std::string& v) { c.effects.ao = parse_ao_method_flag("--ao", v); }});
    t.push_back({"--ao-samples", "ao_samples", "N", "Ambient occlusion", OptionKind::Int, kAoSamplesRange,
                 range_of(kAoSamplesRange) + " (raytraced: " + range_of(kAoRaysRange) + ")", "samples per pixel",
                 "the scene's extras, else " + num(ao.samples), "None", {}, {"--ao", "gtao"},
                 "samples per pixel, " + range_of(kAoSamplesRange) + " (raytraced: " + range_of(kAoRaysRange) + "; default " +
                     num(ao.samples) + "; hybrid: gtao's)",
                 [](RenderCommand& c, const std::string& v) { c.effects.ao_samples = parse_ao_samples(v); }});
    t.push_back({"--ao-hybrid-rays", "ao_hybrid_rays", "N", "Ambient occlusion", OptionKind::Int, kAoHybridRaysSetting,
                 range_of(kAoHybridRaysSetting), "rays per pixel", num(ao.hybrid_rays), num(ao.hybrid_rays), {}, {"--ao", "hybrid"},
                 "hybrid: rays per low-confidence pixel, " + range_of(kAoHybridRaysSetting) + " (default " + num(ao.hybrid_rays) + ")",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.hybrid_rays = parse_setting(kAoHybridRaysSetting, v); }});
    t.push_back({"--ao-radius", "ao_radius", "R", "Ambient occlusion", OptionKind::Number, std::nullopt, "> 0", "world units",
                 "the scene's extras, else 5% of its bounding-sphere radius", "None", {}, {"--ao", "gtao"},
                 "distance limit d of the AO integral, world units, > 0 (default: the\n"
                 "scene's extras, else 5% of its bounding-sphere radius)",
                 [](RenderCommand& c, const std::string& v) { c.effects.ao_radius = parse_ao_radius(v); }});
    t.push_back({"--ao-layers", "ao_layers", num(kAoLayersSetting.lo) + "|" + num(kAoLayersSetting.hi), "Ambient occlusion",
                 OptionKind::Int, kAoLayersSetting, range_of(kAoLayersSetting), "depth layers", num(ao.layers), num(ao.layers), {},
                 {"--ao", "gtao"},
                 "depth layers the screen-space methods read (default " + num(ao.layers) + "); 2 adds the deep\n"
                 "G-buffer's second layer, planes Z2 and N2 (not with --pipeline forward)",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.layers = parse_setting(kAoLayersSetting, v); }});
    t.push_back({"--ao-layer-separation", "ao_layer_separation", "D", "Ambient occlusion", OptionKind::Number, std::nullopt, "> 0",
                 "world units", "a quarter of the AO radius", "None", {}, {"--ao", "gtao", "--ao-layers", "2"},
                 "minimum view-depth gap from layer 1 to layer 2, world units, > 0\n(default: a quarter of the AO radius)",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.layer_separation = parse_ao_length("--ao-layer-separation", v); }});
    t.push_back({"--ao-thickness", "ao_thickness", "T", "Ambient occlusion", OptionKind::Number, std::nullopt, "> 0", "world units",
                 "off, surfaces infinitely thick", "None", {}, {"--ao", "gtao"},
                 "occluder thickness assumed behind every depth-buffer surface, world\n"
                 "units, > 0 (default: off, surfaces infinitely thick)",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.thickness = parse_ao_length("--ao-thickness", v); }});
    t.push_back({"--ao-guard-band", "ao_guard_band", "G", "Ambient occlusion", OptionKind::IntOrAuto, kAoGuardBandSetting,
                 range_of(kAoGuardBandSetting) + " or auto", "pixels", num(ao.guard_band), num(ao.guard_band), {}, {"--ao", "gtao"},
                 "auto, or PIXELS " + range_of(kAoGuardBandSetting) + " (default " + num(ao.guard_band) +
                     ": none): rasterise Z and N G pixels beyond\n"
                     "each edge so screen-space AO sees occluders just off screen (ignored\n"
                     "by raytraced and hybrid, whose rays see them)",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.guard_band = parse_ao_guard_band(v); }});
    t.push_back({"--ao-target-error", "ao_target_error", "E", "Ambient occlusion", OptionKind::Number, std::nullopt, "> 0",
                 "standard error of O", "off", "None", {}, {"--ao", "raytraced"},
                 "with --ao raytraced: adaptive, " + num(kAdaptiveReplicates * kAdaptiveStep) + " rays per pixel at a time (" +
                     num(kAdaptiveReplicates) + " independently\n"
                     "scrambled sequences) until the standard error is <= E (--ao-samples is then\n"
                     "the minimum); writes the AO.rays buffer",
                 [](RenderCommand& c, const std::string& v) {
                     c.frame.ao.target_error = parse_ao_target_error(v);
                     c.target_error_given = true;
                 }});
    t.push_back({"--ao-max-samples", "ao_max_samples", "N", "Ambient occlusion", OptionKind::Int, kAoMaxSamplesSetting,
                 range_of(kAoMaxSamplesSetting), "rays per pixel", num(ao.max_samples), "None", {},
                 {"--ao", "raytraced", "--ao-target-error", "0.01"},
                 "the adaptive mode's cap on rays per pixel, " + range_of(kAoMaxSamplesSetting) + " (default " + num(ao.max_samples) + ")",
                 [](RenderCommand& c, const std::string& v) {
                     c.frame.ao.max_samples = parse_setting(kAoMaxSamplesSetting, v);
                     c.max_samples_given = true;
                 }});
    const std::string res = ao_resolution_name(ao.resolution);
    t.push_back({"--ao-resolution", "ao_resolution", "RES", "Ambient occlusion", OptionKind::Choice, std::nullopt, "", "", res, quoted(res),
                 {ao_resolution_name(1), ao_resolution_name(2), ao_resolution_name(4)}, {"--ao", "gtao"},
                 res + " (default), half or quarter: screen-space AO on planes 2 or 4 times\n"
                       "smaller per side, upsampled with depth and normals (ignored by raytraced)",
                 [](RenderCommand& c, const std::string& v) { c.frame.ao.resolution = parse_ao_resolution_flag(v); }});
}

void add_lighting_and_pipeline(std::vector<RenderOption>& t) {
    const FrameSettings fs;
    t.push_back({"--ambient", "ambient", "L", "Lighting", OptionKind::Number, std::nullopt, ">= 0", "linear radiance",
                 "the scene's; glTF/OBJ 0.15", "None", {}, {}, "ambient light L_a, grey (default: the scene's; glTF/OBJ 0.15)",
                 [](RenderCommand& c, const std::string& v) { c.effects.ambient = vec3(parse_ambient(v)); }});
    t.push_back({"--no-default-light", "no_default_light", "", "Lighting", OptionKind::Switch, std::nullopt, "", "",
                 fs.default_light ? "off (a key light is added)" : "on", "False", {}, {},
                 "do not add a key light to scenes without lights",
                 [](RenderCommand& c, const std::string&) { c.frame.default_light = false; }});
    const std::string pipeline = pipeline_name(fs.pipeline);
    t.push_back({"--pipeline", "pipeline", "NAME", "Pipeline", OptionKind::Choice, std::nullopt, "", "", pipeline, quoted(pipeline),
                 {pipeline_name(Pipeline::Deferred), pipeline_name(Pipeline::Forward), pipeline_name(Pipeline::ForwardZPrepass)}, {},
                 pipeline + " (default), forward (shade at the depth test, overdraw costs shading),\n"
                            "forward-zprepass (depth pre-pass, then shade exactly the visible fragments)",
                 [](RenderCommand& c, const std::string& v) { c.frame.pipeline = parse_pipeline_flag(v); }});
    t.push_back({"--lights", "lights", "N", "Pipeline", OptionKind::Int, kLightsSetting, range_of(kLightsSetting), "point lights",
                 num(fs.extra_lights), num(fs.extra_lights), {}, {},
                 "add N point lights placed in the scene bounds, " + range_of(kLightsSetting) + " (seeded; finite range; default " +
                     num(fs.extra_lights) + ")",
                 [](RenderCommand& c, const std::string& v) { c.frame.extra_lights = parse_setting(kLightsSetting, v); }});
    const std::string culling = light_culling_name(fs.light_culling);
    t.push_back({"--light-culling", "light_culling", "MODE", "Pipeline", OptionKind::Choice, std::nullopt, "", "", culling, quoted(culling),
                 {light_culling_name(LightCulling::None), light_culling_name(LightCulling::Tiled), light_culling_name(LightCulling::Clustered)},
                 {}, culling + " (default), tiled (16x16 tiles, depth bounds), clustered (tiles x depth slices)",
                 [](RenderCommand& c, const std::string& v) { c.frame.light_culling = parse_light_culling_flag(v); }});
    t.push_back({"--ssaa", "ssaa", "K", "Pipeline", OptionKind::Int, kSsaaSetting, range_of(kSsaaSetting), "samples per side", num(fs.ssaa),
                 num(fs.ssaa), {}, {"--size", "8x8"},
                 "render K x K samples per pixel and box-filter them, " + range_of(kSsaaSetting) + " (default " + num(fs.ssaa) + ")",
                 [](RenderCommand& c, const std::string& v) { c.frame.ssaa = parse_setting(kSsaaSetting, v); }});
    const std::string format = gbuffer_format_name(fs.gbuffer_format);
    t.push_back({"--gbuffer-format", "gbuffer_format", "F", "Pipeline", OptionKind::Choice, std::nullopt, "", "", format, quoted(format),
                 {gbuffer_format_name(GBufferFormat::Full), gbuffer_format_name(GBufferFormat::Compact)}, {},
                 format + " (default: 32-bit float channels, the inspected values exact) or compact\n"
                          "(octahedral 2x16-bit N, 8-bit sRGB albedo and specular, 8-bit log shininess;\n"
                          "Z stays float; --pipeline deferred only)",
                 [](RenderCommand& c, const std::string& v) { c.frame.gbuffer_format = parse_gbuffer_format_flag(v); }});
    t.push_back({"--pixel", "", "X,Y", "Pipeline", OptionKind::Text, std::nullopt, "", "pixels", "none", "", {}, {},
                 "print every pass's inputs and outputs at pixel (X, Y)", apply_pixel});
    t.push_back({"--no-cull", "no_cull", "", "Frame graph", OptionKind::Switch, std::nullopt, "", "", fs.no_cull ? "on" : "off", "False",
                 {}, {}, "run every pass and allocate every channel (for comparison with the plan)",
                 [](RenderCommand& c, const std::string&) { c.frame.no_cull = true; }});
    t.push_back({"--threads", "threads", "N", "Execution", OptionKind::Int, kThreadsSetting, range_of(kThreadsSetting), "threads",
                 "all cores", "None", {}, {},
                 "worker threads, " + range_of(kThreadsSetting) + " (default: all cores); results are identical for any N",
                 [](RenderCommand& c, const std::string& v) { c.common.threads = parse_setting(kThreadsSetting, v); }});
}

std::vector<RenderOption> make_render_options() {
    std::vector<RenderOption> t;
    add_image_and_output(t);
    add_ao(t);
    add_lighting_and_pipeline(t);
    return t;
}

// `text`'s words (line breaks are spaces) in lines of at most `width` characters, every line but
// the first indented by `indent` spaces.
std::string wrap(const std::string& text, size_t width, size_t indent) {
    std::string out, line;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find_first_of(" \n", start);
        if (end == std::string::npos) end = text.size();
        const std::string word = text.substr(start, end - start);
        start = end + 1;
        if (word.empty()) continue;
        if (!line.empty() && line.size() + 1 + word.size() > width) {
            out += line + "\n" + std::string(indent, ' ');
            line.clear();
        }
        line += (line.empty() ? "" : " ") + word;
    }
    return out + line;
}

std::string one_line(std::string s) {
    std::replace(s.begin(), s.end(), '\n', ' ');
    return s;
}

// A choice's names, each between `quote`s, comma-separated.
std::string choices_text(const RenderOption& o, const char* quote) {
    std::string out;
    for (const std::string& c : o.choices) out += (out.empty() ? "" : ", ") + std::string(quote) + c + quote;
    return out;
}

// "  name" padded to `column`; a name too long for the column gets a line of its own.
std::string label(const std::string& name, size_t column) {
    const std::string head = "  " + name;
    if (head.size() < column) return head + std::string(column - head.size(), ' ');
    return head + "\n" + std::string(column, ' ');
}
}  // namespace

const std::vector<RenderOption>& render_options() {
    static const std::vector<RenderOption> table = make_render_options();
    return table;
}

const RenderOption* find_render_option_by_flag(const std::string& flag) {
    for (const RenderOption& o : render_options())
        if (o.flag == flag) return &o;
    return nullptr;
}

const RenderOption* find_render_option_by_keyword(const std::string& keyword) {
    for (const RenderOption& o : render_options())
        if (!o.keyword.empty() && o.keyword == keyword) return &o;
    return nullptr;
}

void finish_render_command(RenderCommand& c) {
    c.frame.width = c.common.width;
    c.frame.height = c.common.height;
    check_ao_samples(c.effects.ao, c.effects.ao_samples);
    check_adaptive_ao(c.effects.ao, c.target_error_given, c.max_samples_given);
    check_gbuffer_format(c.frame.gbuffer_format, c.frame.pipeline);
    if (c.pixel_x >= 0 && (c.pixel_x >= c.frame.width || c.pixel_y >= c.frame.height))
        throw UsageError("--pixel " + num(c.pixel_x) + "," + num(c.pixel_y) + " is outside the " + num(c.frame.width) + "x" +
                         num(c.frame.height) + " image");
}

std::string render_options_help() {
    constexpr size_t kColumn = 24;  // where the help text starts, as --help has always printed it
    std::string out, group;
    for (const RenderOption& o : render_options()) {
        if (o.group != group) {
            out += (group.empty() ? "" : "\n") + o.group + ":\n";
            group = o.group;
        }
        std::string help = o.help;
        for (size_t at = help.find('\n'); at != std::string::npos; at = help.find('\n', at + 1)) {
            help.insert(at + 1, kColumn, ' ');
        }
        out += label(o.flag + (o.metavar.empty() ? "" : " " + o.metavar), kColumn) + help + "\n";
    }
    return out;
}

std::string render_options_docstring() {
    constexpr size_t kColumn = 20, kWidth = 100;
    std::string out;
    for (const RenderOption& o : render_options()) {
        if (o.keyword.empty()) continue;
        std::string text = one_line(o.help) + ". Default " + o.python_default;
        if (o.python_default == "None" && !o.default_text.empty()) text += " (" + o.default_text + ")";
        text += ".";
        if (!o.range_text.empty()) text += " Range " + o.range_text + ".";
        if (!o.choices.empty()) text += " One of " + choices_text(o, "'") + ".";
        if (!o.unit.empty()) text += " Unit: " + o.unit + ".";
        text += " Flag " + o.flag + ".";
        // A name too long for the column is followed by two spaces (help() and the tests read
        // "  name  text" as one entry).
        const std::string head = "  " + o.keyword;
        const std::string prefix = head.size() + 2 > kColumn ? head + "  " : head + std::string(kColumn - head.size(), ' ');
        out += prefix + wrap(text, kWidth - kColumn, kColumn) + "\n";
    }
    return out;
}

std::string render_options_signature() {
    std::string out = "render(scene: obscura.Scene, *";
    for (const RenderOption& o : render_options())
        if (!o.keyword.empty()) out += ", " + o.keyword + "=" + o.python_default;
    return out + ") -> obscura.Frame";
}

std::string render_options_markdown() {
    auto cell = [](std::string s) {
        std::string out;
        for (char ch : one_line(s)) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
        return out;
    };
    std::string out = "| flag | Python keyword | default | range or choices | unit | what it does |\n|---|---|---|---|---|---|\n";
    for (const RenderOption& o : render_options()) {
        const std::string flag = "`" + o.flag + (o.metavar.empty() ? "" : " " + o.metavar) + "`";
        const std::string keyword = o.keyword.empty() ? "—" : "`" + o.keyword + "`";
        const std::string range = o.choices.empty() ? o.range_text : choices_text(o, "`");
        out += "| " + cell(flag) + " | " + keyword + " | " + cell(o.default_text) + " | " + cell(range) + " | " + cell(o.unit) +
               " | " + cell(o.help) + " |\n";
    }
    return out;
}

std::string with_render_options_markdown(const std::string& doc) {
    const size_t begin = doc.find(kReadmeOptionsBegin);
    const size_t end = doc.find(kReadmeOptionsEnd);
    if (begin == std::string::npos || end == std::string::npos || end < begin)
        throw Error(std::string("no render option list between the markers '") + kReadmeOptionsBegin + "' and '" +
                    kReadmeOptionsEnd + "'");
    const size_t body = begin + std::string(kReadmeOptionsBegin).size();
    return doc.substr(0, body) + "\n" + render_options_markdown() + doc.substr(end);
}
}  // namespace obscura
