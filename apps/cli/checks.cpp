// One set of checks for the settings the subcommands share (checks.h).
#include "apps/cli/checks.h"

#include <algorithm>
#include <limits>

namespace obscura {

int parse_setting(const IntSetting& s, const std::string& text) { return parse_int(s.flag, text, s.lo, s.hi); }
int check_setting(const IntSetting& s, long long value) { return parse_setting(s, std::to_string(value)); }

void parse_image_size(const std::string& text, int& width, int& height) {
    parse_size("--size", text, kMaxImageSide, width, height);
}

namespace {
// A positive finite number (positive_finite, ao_settings.h), refused in its one wording.
float parse_positive(const std::string& flag, const char* what, const std::string& text) {
    char* end = nullptr;
    const float v = std::strtof(text.c_str(), &end);
    if (text.empty() || *end != '\0' || !positive_finite(v)) throw UsageError(not_positive_message(flag.c_str(), what, text));
    return v;
}
}  // namespace

float parse_ao_radius(const std::string& text) { return parse_positive("--ao-radius", "world units", text); }

float parse_ao_length(const std::string& flag, const std::string& text) { return parse_positive(flag, "world units", text); }

int parse_ao_guard_band(const std::string& text) {
    if (text == "auto") return kAoGuardBandAuto;
    try {
        return parse_setting(kAoGuardBandSetting, text);
    } catch (const UsageError&) {
        throw UsageError(out_of_range_message(kAoGuardBandSetting, text, "(or auto)"));
    }
}

float parse_ao_target_error(const std::string& text) { return parse_positive("--ao-target-error", "a standard error of O", text); }

int parse_ao_samples(const std::string& text) {
    const IntRange any_int{kAoRaysRange.flag, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()};
    try {
        return parse_setting(any_int, text);
    } catch (const UsageError&) {
        throw UsageError(out_of_range_message(kAoRaysRange, text));
    }
}

void check_ao_samples(const std::optional<AoMethod>& method, const std::optional<int>& samples) {
    if (!samples) return;
    const bool known = method && *method != AoMethod::None;
    const IntRange& range = known ? ao_samples_range(*method) : kAoRaysRange;
    if (!range.contains(*samples))
        throw UsageError(out_of_range_message(range, std::to_string(*samples), known ? std::string("for --ao ") + ao_method_name(*method) : ""));
}

void check_adaptive_ao(const std::optional<AoMethod>& method, bool target_error_given, bool max_samples_given) {
    if (!target_error_given && !max_samples_given) return;
    const char* flag = target_error_given ? "--ao-target-error" : "--ao-max-samples";
    if (method != AoMethod::Raytraced)
        throw UsageError(std::string(flag) + " needs --ao raytraced (adaptive sampling is of the ray-traced AO only)");
    if (!target_error_given) throw UsageError("--ao-max-samples needs --ao-target-error (it caps the adaptive mode's rays)");
}

float parse_ambient(const std::string& text) { return parse_float("--ambient", text, 0.0f, 1e30f); }

namespace {
template <class Parse>
auto parse_named(const std::string& flag, const std::string& text, Parse parse) {
    try {
        return parse(text);
    } catch (const UsageError&) {
        throw;
    } catch (const Error& e) {
        // Some stages' messages name the flag already (parse_pipeline's, parse_light_culling's).
        const std::string what = e.what();
        throw UsageError(what.rfind(flag + ":", 0) == 0 ? what : flag + ": " + what);
    }
}
}  // namespace

AoMethod parse_ao_method_flag(const std::string& flag, const std::string& text) { return parse_named(flag, text, parse_ao_method); }
Pipeline parse_pipeline_flag(const std::string& text) { return parse_named("--pipeline", text, parse_pipeline); }
LightCulling parse_light_culling_flag(const std::string& text) { return parse_named("--light-culling", text, parse_light_culling); }
int parse_ao_resolution_flag(const std::string& text) { return parse_named("--ao-resolution", text, parse_ao_resolution); }
GBufferFormat parse_gbuffer_format_flag(const std::string& text) { return parse_named("--gbuffer-format", text, parse_gbuffer_format); }
void check_gbuffer_format(GBufferFormat format, Pipeline pipeline) {
    if (format == GBufferFormat::Compact && pipeline != Pipeline::Deferred)
        throw UsageError(std::string("--gbuffer-format compact needs --pipeline deferred (--pipeline ") + pipeline_name(pipeline) +
                         " shades without a G-buffer, so a compact one would change nothing it computes)");
}

void check_buffer_names(const std::vector<std::string>& names) {
    for (const std::string& b : names) {
        const bool known = b == "all" || std::any_of(buffer_names().begin(), buffer_names().end(),
                                                     [&](const BufferInfo& i) { return i.name == b; });
        if (known) continue;
        std::string all = "all";
        for (const BufferInfo& i : buffer_names()) all += ", " + i.name;
        throw UsageError("--buffers: unknown buffer '" + b + "' (buffers: " + all + ")");
    }
}

std::string parse_choice(const std::string& flag, const std::string& text, const std::vector<std::string>& choices) {
    if (std::find(choices.begin(), choices.end(), text) != choices.end()) return text;
    std::string names;
    for (size_t i = 0; i < choices.size(); ++i) names += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + choices[i];
    throw UsageError(flag + ": expected " + names + ", got '" + text + "'");
}

std::vector<int> parse_int_list(const std::string& flag, const std::string& text, int lo, int hi) {
    std::vector<int> out;
    for (const std::string& item : split_list(text)) out.push_back(parse_int(flag, item, lo, hi));
    if (out.empty()) throw UsageError(flag + ": expected a comma-separated list of whole numbers from " + std::to_string(lo) +
                                      " to " + std::to_string(hi));
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

void read_common(ArgReader& r, CommonOptions& c, const std::string& command) {
    if (r.is("--help") || r.is("-h")) {
        c.help = true;
    } else if (r.is("--out")) {
        c.out = r.value();
    } else if (r.is("--size")) {
        parse_image_size(r.value(), c.width, c.height);
    } else if (r.is("--threads")) {
        c.threads = parse_setting(kThreadsSetting, r.value());
    } else if (r.is("--quiet") || r.is("-q")) {
        c.quiet = true;
    } else if (r.is_flag()) {
        throw UsageError("unknown flag '" + r.name() + "' (see obscura " + command + " --help)");
    } else if (c.scene.empty()) {
        c.scene = r.name();
    } else {
        throw UsageError("more than one scene given ('" + c.scene + "' and '" + r.name() + "')");
    }
}
}  // namespace obscura
