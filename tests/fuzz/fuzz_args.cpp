// libFuzzer target for the command line (apps/cli/): the input's first byte picks the subcommand
// (render, plan, study or profile) and the rest is split at NUL and newline bytes into its
// arguments, read by the very parsers `obscura` runs (parse_render_command and its siblings, over
// args.h's reader and checks.h's one set of checks). Any argument list must be read or refused
// with UsageError/Error, and every accepted setting must lie inside the range checks.h states.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "apps/cli/checks.h"
#include "apps/cli/profile_command.h"
#include "apps/cli/render_command.h"
#include "apps/cli/study_command.h"
#include "core/error.h"
#include "fuzz_support.h"

using namespace obscura;

namespace {
void check_range(const IntSetting& s, int v) {
    if (v < s.lo || v > s.hi) fuzz::finding(std::string(s.flag) + " accepted " + std::to_string(v));
}
void check_size(int w, int h) {
    if (w < 1 || h < 1 || w > kMaxImageSide || h > kMaxImageSide) fuzz::finding("--size accepted " + std::to_string(w) + "x" + std::to_string(h));
}
void check_radius(float r) {
    if (!(std::isfinite(r) && r > 0.0f)) fuzz::finding("--ao-radius accepted " + std::to_string(r));
}
void check_common(const CommonOptions& c) {
    if (c.width != 0 || c.height != 0) check_size(c.width, c.height);
    if (c.threads != 0) check_range(kThreadsSetting, c.threads);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const int which = data[0] % 4;
    std::vector<std::string> args(1);
    for (size_t i = 1; i < size && args.size() <= 64; ++i) {
        const char c = char(data[i]);
        if (c == '\0' || c == '\n') args.emplace_back();
        else args.back() += c;
    }
    try {
        if (which <= 1) {
            const RenderCommand cmd = parse_render_command(which == 0 ? "render" : "plan", args);
            check_common(cmd.common);
            check_size(cmd.frame.width, cmd.frame.height);
            if (cmd.effects.ao_radius) check_radius(*cmd.effects.ao_radius);
            if (cmd.effects.ao_samples)
                check_range(cmd.effects.ao && *cmd.effects.ao != AoMethod::None ? ao_samples_range(*cmd.effects.ao) : kAoRaysRange,
                            *cmd.effects.ao_samples);
            check_range(kSsaaSetting, cmd.frame.ssaa);
            if (cmd.pixel_x != -1 || cmd.pixel_y != -1)
                if (cmd.pixel_x < 0 || cmd.pixel_y < 0) fuzz::finding("--pixel accepted a negative coordinate");
        } else if (which == 2) {
            const StudyCommand cmd = parse_study_command(args);
            if (cmd.threads != 0) check_range(kThreadsSetting, cmd.threads);
            check_size(cmd.settings.width, cmd.settings.height);
            if (cmd.settings.radius) check_radius(*cmd.settings.radius);
            check_range(kReferenceSamplesSetting, cmd.settings.reference_samples);
        } else {
            const ProfileCommand cmd = parse_profile_command(args);
            if (cmd.threads != 0) check_range(kThreadsSetting, cmd.threads);
        }
    } catch (const Error&) {
        // UsageError or a bad value: a clear refusal.
    }
    return 0;
}
