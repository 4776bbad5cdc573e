// The command line of `obscura study` (study_command.h).
#include "apps/cli/study_command.h"

namespace obscura {

std::string study_help() {
    return R"(Usage: obscura study [SCENE] [flags]     (SCENE default: builtin:colonnade)

Renders the AO plane with every method and sample count, times the AO pass (median of --runs),
scores it against a ray-traced reference, and writes study.csv, study.json, study.svg,
study.html, reference.png/.exr and runs/<method>-<samples>.{ao.png,error.png,error.exr}.

  --out DIR                 output folder (default out/study)
  --size WxH                image size (default 480x270; at most 16384 per side)
  --camera N                the scene's camera N (default: its first, else one framing the scene)
  --methods LIST            comma-separated (default crytek,hemisphere,hbao,gtao,ssdo,raytraced)
  --samples LIST            sample counts of the screen-space methods, 1..1024 (default 4,8,16,32,64;
                            rows in increasing order, repeats dropped)
  --raytraced-samples LIST  sample counts of the raytraced method (default 1,2,4,8,16,32,64,128,256)
  --reference-samples N     samples of the reference (default 1024; the study's truth should have >= 1024)
  --runs N                  timed runs per row, after one warm-up (default 5)
  --timing median|min       the runs' statistic that the plot and Pareto front use (default median;
                            min is the steadier figure on a loaded machine)
  --ao-radius R             distance limit d, > 0 (default: the scene's extras, else 0.5)
  --threads N               worker threads (default: all cores)
  --quiet                   no progress on stderr
  --allow-external-uris     let the scene's URIs name files outside its folder
)";
}

StudyCommand parse_study_command(const std::vector<std::string>& args) {
    StudyCommand c;
    CommonOptions common;
    common.out = c.settings.out;
    common.width = c.settings.width;
    common.height = c.settings.height;
    ArgReader r(args);
    while (!common.help && r.next()) {
        if (r.is("--camera")) {
            c.settings.camera = parse_setting(kCameraSetting, r.value());
        } else if (r.is("--methods")) {
            c.settings.methods.clear();
            for (const std::string& m : split_list(r.value())) {
                const AoMethod method = parse_ao_method_flag("--methods", m);
                if (method == AoMethod::None) throw UsageError("--methods: 'none' is not a method to study");
                c.settings.methods.push_back(method);
            }
            if (c.settings.methods.empty()) throw UsageError("--methods: expected a comma-separated list of methods");
        } else if (r.is("--samples")) {
            c.settings.samples = parse_int_list("--samples", r.value(), 1, 1024);
        } else if (r.is("--raytraced-samples")) {
            c.settings.raytraced_samples = parse_int_list("--raytraced-samples", r.value(), 1, 65536);
        } else if (r.is("--reference-samples")) {
            c.settings.reference_samples = parse_setting(kReferenceSamplesSetting, r.value());
        } else if (r.is("--runs")) {
            c.settings.runs = parse_int("--runs", r.value(), 1, 1000);
        } else if (r.is("--ao-radius")) {
            c.settings.radius = parse_ao_radius(r.value());
        } else if (r.is("--timing")) {
            c.settings.timing_min = parse_choice("--timing", r.value(), {"median", "min"}) == "min";
        } else {
            read_common(r, common, "study");
        }
    }
    c.help = common.help;
    c.scene = common.scene.empty() ? "builtin:colonnade" : common.scene;
    c.settings.out = common.out;
    c.settings.width = common.width;
    c.settings.height = common.height;
    c.settings.progress = !common.quiet;
    c.threads = common.threads;
    return c;
}
}  // namespace obscura
