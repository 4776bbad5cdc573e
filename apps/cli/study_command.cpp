// The command line of `obscura study` (study_command.h).
#include "apps/cli/study_command.h"

#include <cstdio>

#include "frame/scene_effects.h"
#include "scene/scene.h"

namespace obscura {

std::string study_help() {
    std::string fast, all;
    for (const StudyAxis& a : study_axes()) {
        all += (all.empty() ? "" : ",") + a.name;
        if (a.fast) fast += (fast.empty() ? "" : ",") + a.name;
    }
    std::string h = R"(Usage: obscura study [SCENE] [flags]     (SCENE default: builtin:colonnade)

Renders the AO plane with every method and sample count, times the AO pass (median of --runs),
scores it against a ray-traced reference, and writes study.csv, study.json, study.svg,
study.html, reference.png/.exr and runs/<method>-<samples>[-<variant>].{ao.png,error.png,error.exr}.
Each row: RMSE, MAE, bias (mean signed error) and outliers (fraction of pixels off by > 0.1).
At the end, on stdout: the budget table, per RMSE budget (0.15, 0.10, 0.06, 0.04, 0.02, 0.01)
the cheapest configuration that reaches it (also in study.json and study.html).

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
  --axes LIST               settings swept beyond method and samples, comma-separated, or none
                            (default: the fast set, AXES_FAST; all: AXES_ALL). Each adds rows
                            labelled by their variant; the baseline rows are always there
  --ao-radius R             distance limit d, > 0 (default: the scene's extras, else RADIUS_DEFAULT)
  --all-scenes              the built-in scenes and a choice of ../shared's (DamagedHelmet, FZKHaus,
                            StanfordBunny, CesiumMilkTruck; absent ones skipped), one study each in
                            OUT/<scene>/, and OUT/index.html, index.json, budgets.md comparing them
                            (several minutes). The shared folder: $OBSCURA_SHARED_DIR, ../shared or shared
  --budget-markdown         print the budget table(s) on stdout as Markdown (README's table)
  --threads N               worker threads (default: all cores)
  --quiet                   no progress on stderr
  --allow-external-uris     let the scene's URIs name files outside its folder
)";
    auto put = [&](const std::string& key, const std::string& value) { h.replace(h.find(key), key.size(), value); };
    put("AXES_FAST", fast);
    put("AXES_ALL", all);
    char fitted[96];
    std::snprintf(fitted, sizeof fitted, "%g%% of its bounding-sphere radius", 100.0 * kDefaultAoRadiusFraction);
    put("RADIUS_DEFAULT", fitted);
    h += "\nAxes:\n";
    for (const StudyAxis& a : study_axes()) h += "  " + a.name + (a.fast ? " (fast)" : "") + ": " + a.description + "\n";
    return h;
}

StudyCommand parse_study_command(const std::vector<std::string>& args) {
    StudyCommand c;
    CommonOptions common;
    common.out = c.settings.out;
    common.width = c.settings.width;
    common.height = c.settings.height;
    c.settings.variants = study_variants(default_study_axes());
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
            c.settings.samples = parse_int_list("--samples", r.value(), kAoSamplesRange.lo, kAoSamplesRange.hi);
        } else if (r.is("--raytraced-samples")) {
            c.settings.raytraced_samples = parse_int_list("--raytraced-samples", r.value(), kAoRaysRange.lo, kAoRaysRange.hi);
        } else if (r.is("--reference-samples")) {
            c.settings.reference_samples = parse_setting(kReferenceSamplesSetting, r.value());
        } else if (r.is("--runs")) {
            c.settings.runs = parse_int("--runs", r.value(), 1, 1000);
        } else if (r.is("--ao-radius")) {
            c.settings.radius = parse_ao_radius(r.value());
        } else if (r.is("--axes")) {
            const std::string v = r.value();
            std::vector<std::string> names;
            if (v == "all") {
                for (const StudyAxis& a : study_axes()) names.push_back(a.name);
            } else if (v != "none") {
                names = split_list(v);
                if (names.empty()) throw UsageError("--axes: expected a comma-separated list of axes, all or none");
            }
            try {
                c.settings.variants = study_variants(names);
            } catch (const Error& e) {
                throw UsageError(std::string("--axes: ") + e.what());
            }
        } else if (r.is("--all-scenes")) {
            c.all_scenes = true;
        } else if (r.is("--budget-markdown")) {
            c.budget_markdown = true;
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
    if (c.all_scenes && !common.scene.empty()) throw UsageError("--all-scenes: takes no SCENE (it runs its own list)");
    return c;
}

void run_study_command(const StudyCommand& c) {
    if (!c.all_scenes) {
        const StudyResult r = run_study(load_scene(c.scene), c.settings);
        std::fputs((c.budget_markdown ? study_budget_markdown(r) : study_budget_text(r)).c_str(), stdout);
        return;
    }
    const StudyAllResult all = run_study_all(study_all_scenes(find_shared_dir()), c.settings);
    if (c.budget_markdown) {
        std::fputs(study_index_markdown(all).c_str(), stdout);
        return;
    }
    for (const StudyResult& r : all.results) std::fputs((study_budget_text(r) + "\n").c_str(), stdout);
}
}  // namespace obscura
