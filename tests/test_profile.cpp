// obscura profile as a library: the crossover interpolation and the writers on hand-made rows, and
// a tiny sweep end to end (rows in order, every file written, the counters each pipeline implies).
#include <gtest/gtest.h>
#include <tbb/task_arena.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "profile/profile.h"

namespace fs = std::filesystem;
using namespace obscura;

namespace {
std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
size_t count(const std::string& s, const std::string& what) {
    size_t n = 0;
    for (size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
    return n;
}
ProfileRow row(int layers, int lights, const char* culling, const char* pipeline, double ms) {
    ProfileRow r;
    r.layers = layers;
    r.lights = lights;
    r.culling = culling;
    r.pipeline = pipeline;
    r.median_ms = r.min_ms = r.max_ms = r.wall_median_ms = r.cpu_median_ms = ms;
    r.fragments = 300;
    r.covered = 100;
    return r;
}
// One layer, lights {1, 16}, culling none: forward goes 1 -> 4 ms, deferred stays at 2 ms, and
// forward-zprepass stays above both (no crossing).
ProfileResult hand_made() {
    ProfileResult r;
    r.settings.scene = "builtin:plane?a=\"<&>\"";
    r.settings.width = 32;
    r.settings.height = 18;
    r.settings.lights = {1, 16};
    r.settings.layers = {1};
    r.settings.runs = 3;
    r.threads = 2;
    for (int n : r.settings.lights)
        for (const char* c : kProfileCulling) {
            r.rows.push_back(row(1, n, c, "forward", n == 1 ? 1.0 : 4.0));
            r.rows.push_back(row(1, n, c, "forward-zprepass", 8.0));
            r.rows.push_back(row(1, n, c, "deferred", 2.0));
        }
    r.crossovers = crossovers(r.rows, r.settings.layers, r.settings.lights);
    return r;
}
}  // namespace

TEST(ProfileCrossovers, LogLogInterpolationOnHandMadeRows) {
    const ProfileResult r = hand_made();
    // log(ms) of forward minus deferred is log(1/2) at 1 light and log(4/2) at 16: the crossing is
    // halfway in log(lights), at 4 lights and 2 ms, once per culling mode.
    ASSERT_EQ(r.crossovers.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        const Crossover& c = r.crossovers[i];
        EXPECT_EQ(c.culling, kProfileCulling[i]);
        EXPECT_EQ(c.a, "forward");
        EXPECT_EQ(c.b, "deferred");
        EXPECT_NEAR(c.lights, 4.0, 1e-9);
        EXPECT_NEAR(c.ms, 2.0, 1e-9);
    }
    // Curves that touch without changing sides do not cross.
    std::vector<ProfileRow> rows = {row(1, 1, "none", "forward", 2.0), row(1, 4, "none", "forward", 3.0),
                                    row(1, 1, "none", "deferred", 2.0), row(1, 4, "none", "deferred", 1.0)};
    EXPECT_TRUE(crossovers(rows, {1}, {1, 4}).empty());
}

TEST(ProfileWriters, CsvJsonSvgHtmlFromHandMadeRows) {
    const ProfileResult r = hand_made();
    const std::string csv = profile_csv(r);
    EXPECT_EQ(count(csv, "\n"), 1 + r.rows.size());
    EXPECT_EQ(csv.substr(0, csv.find('\n')),
              "scene,width,height,threads,layers,lights,pipeline,light_culling,runs,metric,median_ms,min_ms,max_ms,wall_median_ms,"
              "cpu_median_ms,fragments,covered_pixels,depth_complexity,fragments_shaded,light_evaluations,bytes_read,bytes_written,"
              "gbuffer_bytes");
    // forward-zprepass rasterizes twice, so its depth complexity halves its fragments.
    EXPECT_NE(csv.find(",1,16,forward-zprepass,tiled,3,wall,8.0000,8.0000,8.0000,8.0000,8.0000,300,100,1.500,"), std::string::npos) << csv;
    EXPECT_NE(csv.find(",1,1,forward,none,3,wall,1.0000,1.0000,1.0000,1.0000,1.0000,300,100,3.000,"), std::string::npos) << csv;

    const nlohmann::json j = nlohmann::json::parse(profile_json(r));
    EXPECT_EQ(j["configurations"].size(), r.rows.size());
    EXPECT_EQ(j["threads"], 2);
    EXPECT_EQ(j["metric"], "wall");
    EXPECT_EQ(j["order"], "back-to-front");
    ASSERT_EQ(j["crossovers"].size(), 3u);
    EXPECT_NEAR(j["crossovers"][0]["lights"].get<double>(), 4.0, 1e-9);

    const std::string svg = profile_svg(r);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_EQ(count(svg, "<polyline"), 3u * 3u);  // a curve per pipeline in each culling panel
    EXPECT_EQ(count(svg, "<circle") - 1, 3u);     // a ring per crossover, and the legend's
    // The scene's name is text in the page: escaped, quotes included (it also stands in attributes).
    EXPECT_EQ(svg.find("\"<&>\""), std::string::npos);
    EXPECT_NE(svg.find("&quot;&lt;&amp;&gt;&quot;"), std::string::npos);

    const std::string html = profile_html(r, svg);
    EXPECT_NE(html.find(svg), std::string::npos);  // the plot inline: one file, no network
    EXPECT_EQ(html.find("\"<&>\""), std::string::npos);
    EXPECT_NE(html.find("forward and deferred cross at ~4 lights (2.00 ms)"), std::string::npos) << html;
}

TEST(ProfileScenes, LayersParameter) {
    EXPECT_TRUE(is_layered_scene("builtin:spheres"));
    EXPECT_TRUE(is_layered_scene("builtin:spheres?n=2"));
    EXPECT_FALSE(is_layered_scene("builtin:cornell"));
    EXPECT_EQ(with_layers("builtin:spheres", 3), "builtin:spheres?layers=3");
    EXPECT_EQ(with_layers("builtin:spheres?n=2&layers=7&seg=8", 3), "builtin:spheres?n=2&seg=8&layers=3");
}

TEST(ProfileSweep, TinySweepEndToEnd) {
    const fs::path dir = fs::temp_directory_path() / ("obscura_test_profile_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    ProfileSettings s;
    s.scene = "builtin:spheres?n=2&seg=8";
    s.width = 40;
    s.height = 24;
    s.lights = {0, 4};
    s.layers = {1, 2};
    s.runs = 2;
    s.out = dir.string();
    s.progress = false;
    ProfileResult r;
    tbb::task_arena arena(1);
    arena.execute([&] { r = run_profile(s); });
    EXPECT_EQ(r.threads, 1) << "the arena it ran in";
    EXPECT_TRUE(r.layered);
    ASSERT_EQ(r.rows.size(), 2u * 2u * 9u);
    size_t i = 0;
    for (int layers : s.layers)
        for (int lights : s.lights)
            for (const char* c : kProfileCulling)
                for (const char* p : kProfilePipelines) {
                    const ProfileRow& row = r.rows[i++];
                    SCOPED_TRACE(std::to_string(layers) + " " + std::to_string(lights) + " " + c + " " + p);
                    EXPECT_EQ(row.layers, layers);
                    EXPECT_EQ(row.lights, lights);
                    EXPECT_EQ(row.culling, c);
                    EXPECT_EQ(row.pipeline, p);
                    EXPECT_GT(row.covered, 0u);
                    EXPECT_GT(row.median_ms, 0.0);
                    EXPECT_LE(row.min_ms, row.median_ms);
                    EXPECT_LE(row.median_ms, row.max_ms);
                    EXPECT_GT(row.fragments_shaded, 0u);
                }
    // The same view in every configuration of a scene: the same pixels covered, and deferred and
    // the depth pre-pass shade each covered pixel once (so their depth complexities agree).
    for (size_t k = 0; k < r.rows.size(); k += 3) {
        const ProfileRow &fwd = r.rows[k], &pre = r.rows[k + 1], &def = r.rows[k + 2];
        EXPECT_EQ(fwd.covered, def.covered);
        EXPECT_EQ(pre.covered, def.covered);
        EXPECT_EQ(pre.fragments_shaded, def.fragments_shaded);
        EXPECT_EQ(pre.depth_complexity(), def.depth_complexity());
        EXPECT_GE(fwd.fragments_shaded, def.fragments_shaded) << "forward shades every fragment that passes the depth test";
    }
    // Two layers stacked in depth: more fragments per covered pixel than one.
    EXPECT_GT(r.rows[2 * 9 + 2].depth_complexity(), r.rows[2].depth_complexity());
    for (const char* f : {"profile.csv", "profile.json", "profile.svg", "profile.html"}) {
        ASSERT_TRUE(fs::exists(dir / f)) << f;
        EXPECT_GT(fs::file_size(dir / f), 0u) << f;
    }
    EXPECT_EQ(slurp(dir / "profile.csv"), profile_csv(r));
    EXPECT_EQ(slurp(dir / "profile.json"), profile_json(r));
    EXPECT_EQ(slurp(dir / "profile.html"), profile_html(r, profile_svg(r)));

    // A scene without layers= is swept as it is: one depth complexity.
    s.scene = "builtin:cornell";
    s.lights = {1};
    arena.execute([&] { r = run_profile(s); });
    EXPECT_FALSE(r.layered);
    EXPECT_EQ(r.settings.layers, std::vector<int>{1});
    EXPECT_EQ(r.rows.size(), 9u);
    fs::remove_all(dir);
}
