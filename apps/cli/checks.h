#pragma once
// One set of checks for the settings the subcommands (and the Python module's keywords) share:
// each setting's flag name and range are stated once, here, and every reader of that setting
// goes through the same function, so a value is accepted, refused and worded the same way by
// `render`, `plan`, `study`, `profile` and `obscura.render(...)`. Every refusal is UsageError
// (exit code 1; Python's ValueError) naming the flag.
#include <optional>
#include <string>
#include <vector>

#include "apps/cli/args.h"
#include "frame/frame.h"

namespace obscura {
// --size and the Python module's size= are checked against frame.h's kMaxImageSide.

// A whole-number setting: its flag and its range, inclusive. The ranges the frame and its kernels
// also read are theirs (ssao/ao_settings.h, frame/frame.h), named here, never restated.
using IntSetting = IntRange;
inline constexpr IntSetting kThreadsSetting{"--threads", 1, 1024};
inline constexpr IntSetting kCameraSetting{"--camera", 0, 1 << 20};
inline constexpr IntSetting kAoHybridRaysSetting = kAoHybridRaysRange;
inline constexpr IntSetting kLightsSetting = kLightsRange;
inline constexpr IntSetting kSsaaSetting = kSsaaRange;
inline constexpr IntSetting kReferenceSamplesSetting{"--reference-samples", kAoRaysRange.lo, kAoRaysRange.hi};
inline constexpr IntSetting kAoLayersSetting = kAoLayersRange;
inline constexpr IntSetting kAoMaxSamplesSetting = kAoMaxSamplesRange;

int parse_setting(const IntSetting& s, const std::string& text);
int check_setting(const IntSetting& s, long long value);  // the same check for a number given as a number

// --size WxH: each side from 1 to kMaxImageSide.
void parse_image_size(const std::string& text, int& width, int& height);
// --ao-radius R: the AO integral's distance limit, a positive finite length. 0 is refused: an
// integral over no distance sees no occluder, which is --ao none (and the ray-traced reference
// has no rays to trace), so the one rule for every subcommand is R > 0.
float parse_ao_radius(const std::string& text);
// --ao-layer-separation D and --ao-thickness T: positive finite lengths (world units); `flag` names which.
float parse_ao_length(const std::string& flag, const std::string& text);
// --ao-guard-band auto|PIXELS: PIXELS a whole number from 0 to kAoGuardBandMax; auto is
// kAoGuardBandAuto (AoSettings::guard_band).
inline constexpr IntSetting kAoGuardBandSetting = kAoGuardBandRange;
int parse_ao_guard_band(const std::string& text);
// --ao-target-error E: adaptive ray-traced AO's per-pixel standard error, a positive finite number.
float parse_ao_target_error(const std::string& text);
// --ao-samples N: a whole number, whose range is the method's (ao_samples_range); the method may come
// after it, or from the scene's extras. check_ao_samples holds it to that range once both are known
// (UsageError "--ao-samples: expected a whole number from 1 to 1024 for --ao gtao, got '4096'");
// without a method, to the widest (raytraced's), and the frame then checks the scene's method.
int parse_ao_samples(const std::string& text);
void check_ao_samples(const std::optional<AoMethod>& method, const std::optional<int>& samples);
// --ao-target-error and --ao-max-samples apply to --ao raytraced only: UsageError otherwise.
void check_adaptive_ao(const std::optional<AoMethod>& method, bool target_error_given, bool max_samples_given);
// --ambient L: a grey radiance, >= 0.
float parse_ambient(const std::string& text);
// The named choices: the stages' own parsers, their Error (which lists the valid names) turned
// into UsageError with the flag in front.
AoMethod parse_ao_method_flag(const std::string& flag, const std::string& text);
Pipeline parse_pipeline_flag(const std::string& text);
LightCulling parse_light_culling_flag(const std::string& text);
int parse_ao_resolution_flag(const std::string& text);  // --ao-resolution full|half|quarter -> 1, 2, 4
GBufferFormat parse_gbuffer_format_flag(const std::string& text);  // --gbuffer-format full|compact
// --gbuffer-format compact needs --pipeline deferred (the only pipeline that shades from a G-buffer).
void check_gbuffer_format(GBufferFormat format, Pipeline pipeline);
// --buffers LIST: every name is a buffer_names() entry or "all"; UsageError listing them.
void check_buffer_names(const std::vector<std::string>& names);
// One of `choices` (--timing, --order, --metric): UsageError listing them.
std::string parse_choice(const std::string& flag, const std::string& text, const std::vector<std::string>& choices);
// "a,b,c": whole numbers from lo to hi, at least one, returned sorted with repeats removed (a list
// of sample or light counts is a set of sweep points; the rows come out in increasing order).
std::vector<int> parse_int_list(const std::string& flag, const std::string& text, int lo, int hi);

// What every subcommand reads the same way: --help/-h, --out DIR, --size WxH, --threads N,
// --quiet/-q and the one SCENE positional. The caller fills in its defaults first.
struct CommonOptions {
    std::string scene;
    std::string out;
    int width = 0, height = 0;
    int threads = 0;  // 0: all cores
    bool quiet = false;
    bool help = false;
};
// Reads r's current argument as one of the common flags or the scene; any other flag, or a
// second scene, is UsageError (naming `command` for its --help). Call it after the subcommand's
// own flags: `else read_common(r, common, "study");`.
void read_common(ArgReader& r, CommonOptions& common, const std::string& command);
}  // namespace obscura
