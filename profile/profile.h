#pragma once
// `obscura profile`: forward against deferred. Renders a scene with every pipeline (forward,
// forward-zprepass, deferred) and light-culling mode (none, tiled, clustered) for each light count
// and depth complexity, times each configuration (median of several renders after one warm-up,
// the nine configurations of a light count interleaved), and writes profile.csv, profile.json,
// profile.svg (frame time against light count, one curve per pipeline, crossovers marked) and
// profile.html (the plot and the counters that explain it; no network).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace obscura {
struct ProfileSettings {
    std::string scene;  // a scene spec; builtin:spheres gets one layers= per depth complexity
    int width = 480, height = 270;
    std::vector<int> lights{1, 4, 16, 64, 256, 1024};  // --lights N added per configuration, increasing
    std::vector<int> layers{1, 4};  // builtin:spheres' layers=, increasing; other scenes are swept as they are
    int runs = 5;                   // timed renders per configuration, after one warm-up
    bool back_to_front = true;      // submit triangles farthest first (forward shading's worst case)
    bool cpu_metric = false;        // plot and compare process CPU time instead of wall time
    std::string out = "out/profile";
    bool progress = true;  // one line per configuration on stderr
};

// Whether a scene spec has a depth-complexity parameter (builtin:spheres' layers=).
bool is_layered_scene(const std::string& spec);
// builtin:spheres with layers=L (replacing any layers= in the spec).
std::string with_layers(const std::string& spec, int layers);

struct ProfileRow {
    int layers = 1, lights = 0;
    std::string pipeline, culling;
    double median_ms = 0, min_ms = 0, max_ms = 0;  // the plotted metric (wall or cpu)
    double wall_median_ms = 0, cpu_median_ms = 0;
    std::map<std::string, double> pass_ms;  // median of each pass
    uint64_t fragments = 0, fragments_shaded = 0, light_evaluations = 0, bytes_read = 0, bytes_written = 0;
    uint64_t covered = 0, gbuffer_bytes = 0;
    // Fragments per covered pixel of one geometry pass (forward-zprepass rasterizes twice).
    double depth_complexity() const;
};

// Where two pipelines' curves (same layers and culling) cross between consecutive light counts,
// interpolated in log-log.
struct Crossover {
    int layers = 1;
    std::string culling, a, b;
    double lights = 0, ms = 0;
};
std::vector<Crossover> crossovers(const std::vector<ProfileRow>& rows, const std::vector<int>& layers,
                                  const std::vector<int>& lights);

struct ProfileResult {
    ProfileSettings settings;  // as swept: layers is {1} for a scene without layers=
    int threads = 0;
    bool layered = false;
    std::vector<ProfileRow> rows;  // layers outer, then lights, then culling, then pipeline
    std::vector<Crossover> crossovers;
};

// The pipelines and light-culling modes swept, in row order, and each pipeline's plot colour.
extern const char* const kProfilePipelines[3];
extern const char* const kProfileCulling[3];

// Runs the sweep on the current task arena's threads and writes every file into settings.out.
ProfileResult run_profile(const ProfileSettings& settings);

// The files, from a result (run_profile calls these; exposed for tests). profile_report.cpp.
std::string profile_csv(const ProfileResult& r);
std::string profile_json(const ProfileResult& r);
std::string profile_svg(const ProfileResult& r);
std::string profile_html(const ProfileResult& r, const std::string& svg);
}  // namespace obscura
