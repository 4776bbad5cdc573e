// obscura study: the error metrics and Pareto front against hand-computed values, and a tiny
// study end to end (every file written, CSV and JSON agreeing, the raytraced error shrinking).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "apps/cli/study_command.h"
#include "core/image_io.h"
#include "gbuffer/gbuffer.h"
#include "rasterizer/view.h"
#include "scene/scene.h"
#include "study/study.h"
#include "test_support.h"

namespace fs = std::filesystem;
using namespace obscura;

namespace {
Plane<float> plane(int w, int h, std::vector<float> v) {
    Plane<float> p(w, h);
    for (size_t i = 0; i < v.size(); ++i) p.data[i] = v[i];
    return p;
}
std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
    std::vector<std::vector<std::string>> rows;
    std::stringstream ss(text);
    std::string line;
    while (std::getline(ss, line)) {
        std::vector<std::string> cells;
        std::stringstream ls(line);
        std::string c;
        while (std::getline(ls, c, ',')) cells.push_back(c);
        rows.push_back(cells);
    }
    return rows;
}
}  // namespace

TEST(StudyMetrics, HandComputedOnSyntheticPlanes) {
    // Values exact in binary, so every error is exact: e = 0.125, -0.25, 0, 0.25, (masked out), 0.
    Plane<float> est = plane(3, 2, {0.5f, 0.25f, 0.0f, 0.75f, 0.375f, 1.0f});
    Plane<float> ref = plane(3, 2, {0.375f, 0.5f, 0.0f, 0.5f, 1.0f, 1.0f});
    std::vector<uint8_t> mask{1, 1, 1, 1, 0, 1};
    AoErrorMetrics m = ao_error_metrics(est, ref, mask);
    EXPECT_EQ(m.pixels, 5u);
    EXPECT_DOUBLE_EQ(m.bias, 0.125 / 5);                                           // (0.125 - 0.25 + 0.25) / 5
    EXPECT_DOUBLE_EQ(m.mae, 0.625 / 5);                                            // (0.125 + 0.25 + 0.25) / 5
    EXPECT_DOUBLE_EQ(m.rmse, std::sqrt((0.015625 + 0.0625 + 0.0625) / 5));         // 0.16770509...
    EXPECT_NEAR(m.rmse, 0.167705098, 1e-9);
    EXPECT_DOUBLE_EQ(m.over, 3.0 / 5);                                             // 0.125, 0.25, 0.25 > 0.1
    // The threshold is strict: |e| = 0.125 is not over 0.125.
    EXPECT_DOUBLE_EQ(ao_error_metrics(est, ref, mask, 0.125f).over, 2.0 / 5);
    // The masked-out pixel (error -0.625) counts when unmasked.
    AoErrorMetrics all = ao_error_metrics(est, ref, std::vector<uint8_t>(6, 1));
    EXPECT_EQ(all.pixels, 6u);
    EXPECT_DOUBLE_EQ(all.bias, (0.125 - 0.625) / 6);
    EXPECT_DOUBLE_EQ(all.mae, 1.25 / 6);
}

TEST(StudyMetrics, PerfectEstimateEmptyMaskAndMismatch) {
    Plane<float> a = plane(2, 2, {0.1f, 0.7f, 0.3f, 0.9f});
    AoErrorMetrics m = ao_error_metrics(a, a, std::vector<uint8_t>(4, 1));
    EXPECT_EQ(m.rmse, 0.0);
    EXPECT_EQ(m.mae, 0.0);
    EXPECT_EQ(m.bias, 0.0);
    EXPECT_EQ(m.over, 0.0);
    AoErrorMetrics none = ao_error_metrics(a, plane(2, 2, {1, 1, 1, 1}), std::vector<uint8_t>(4, 0));
    EXPECT_EQ(none.pixels, 0u);
    EXPECT_EQ(none.rmse, 0.0);
    EXPECT_THROW(ao_error_metrics(a, Plane<float>(3, 2), std::vector<uint8_t>(6, 1)), Error);
    EXPECT_THROW(ao_error_metrics(a, a, std::vector<uint8_t>(3, 1)), Error);
}

TEST(StudyPareto, HandMadePoints) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    std::vector<CostError> p{
        {1.0, 0.5},   // 0: front
        {2.0, 0.3},   // 1: front
        {2.0, 0.4},   // 2: same cost as 1, worse error
        {3.0, 0.35},  // 3: dearer and worse than 1
        {4.0, 0.1},   // 4: front
        {4.0, 0.1},   // 5: duplicate of 4: only the first kept
        {0.5, 0.9},   // 6: front (cheapest)
        {5.0, 0.2},   // 7: dearer and worse than 4
        {nan, 0.0},   // 8: ignored
        {6.0, 0.05},  // 9: front (most accurate)
        {0.5, 1.0},   // 10: same cost as 6, worse
    };
    EXPECT_EQ(pareto_front(p), (std::vector<size_t>{6, 0, 1, 4, 9}));
    EXPECT_TRUE(pareto_front({}).empty());
    EXPECT_EQ(pareto_front({{1.0, 1.0}}), (std::vector<size_t>{0}));
    // Equal error at a higher cost is dominated.
    EXPECT_EQ(pareto_front({{2.0, 0.5}, {1.0, 0.5}}), (std::vector<size_t>{1}));
}

TEST(StudyColourMap, DivergingEndsAndMiddle) {
    uint8_t lo[3], mid[3], hi[3], below[3];
    diverging_colour(0.0f, lo);
    diverging_colour(0.5f, mid);
    diverging_colour(1.0f, hi);
    diverging_colour(-3.0f, below);
    EXPECT_GT(lo[2], lo[0]);  // blue for E < R
    EXPECT_GT(hi[0], hi[2]);  // red for E > R
    EXPECT_EQ(mid[0], mid[1]);
    EXPECT_EQ(mid[1], mid[2]);  // neutral grey at zero error
    for (int c = 0; c < 3; ++c) EXPECT_EQ(below[c], lo[c]);
}

TEST(StudyCommandLine, DefaultsAndErrors) {
    StudyCommand c = parse_study_command({});
    EXPECT_EQ(c.scene, "builtin:colonnade");
    EXPECT_EQ(c.settings.width, 480);
    EXPECT_GE(c.settings.reference_samples, 1024);
    EXPECT_EQ(c.settings.methods.size(), 6u);
    c = parse_study_command({"builtin:cornell", "--samples", "2,8", "--methods=gtao,raytraced", "--runs", "3", "--size", "32x16"});
    EXPECT_EQ(c.scene, "builtin:cornell");
    EXPECT_EQ(c.settings.samples, (std::vector<int>{2, 8}));
    EXPECT_EQ(c.settings.methods, (std::vector<AoMethod>{AoMethod::Gtao, AoMethod::Raytraced}));
    EXPECT_EQ(c.settings.runs, 3);
    EXPECT_EQ(c.settings.width, 32);
    EXPECT_THROW(parse_study_command({"--samples", "4,x"}), UsageError);
    EXPECT_THROW(parse_study_command({"--methods", "none"}), UsageError);
    EXPECT_THROW(parse_study_command({"--methods", "bogus"}), UsageError);
    EXPECT_THROW(parse_study_command({"--bogus"}), UsageError);
    EXPECT_THROW(parse_study_command({"a", "b"}), UsageError);
    EXPECT_THROW(parse_study_command({"--runs", "0"}), UsageError);
    EXPECT_THROW(parse_study_command({"--timing", "mean"}), UsageError);
    EXPECT_TRUE(parse_study_command({"--timing", "min"}).settings.timing_min);
    EXPECT_FALSE(c.settings.timing_min);
    EXPECT_FALSE(c.settings.radius.has_value()) << "no --ao-radius: the scene's extras decide";
    // Sample counts are sweep points: increasing, each once.
    c = parse_study_command({"--samples", "16,4,16,8", "--raytraced-samples=64,1,64"});
    EXPECT_EQ(c.settings.samples, (std::vector<int>{4, 8, 16}));
    EXPECT_EQ(c.settings.raytraced_samples, (std::vector<int>{1, 64}));
}

// The study reads the scene's extras through the same resolution as render, so a malformed value
// is bad input (Error naming the scene), where the study's own reader used to skip it silently.
TEST(StudyCommandLine, SceneExtrasRadiusAndMalformedExtras) {
    const fs::path dir = fs::path(OBSCURA_BINARY_DIR) / ("test_study_extras." + std::to_string(::getpid()));
    fs::remove_all(dir);
    Scene scene = load_scene("builtin:cornell");
    StudySettings s;
    s.width = 16;
    s.height = 12;
    s.methods = {AoMethod::Gtao};
    s.samples = {4};
    s.reference_samples = 4;
    s.runs = 1;
    s.out = dir.string();
    s.progress = false;
    for (const char* extras : {R"({"obscura": {"ao_radius": "big"}})", R"({"obscura": {"ao_radius": 0}})",
                               R"({"obscura": {"ao": 3}})", R"({"obscura": {"ao_samples": "many"}})", R"({"obscura": 1})"}) {
        SCOPED_TRACE(extras);
        scene.extras_json = extras;
        try {
            run_study(scene, s);
            ADD_FAILURE() << "malformed extras were accepted";
        } catch (const UsageError& e) {
            ADD_FAILURE() << "bad input reported as a bad command line: " << e.what();
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(scene.name), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find("extras.obscura"), std::string::npos) << e.what();
        }
    }
    scene.extras_json = R"({"obscura": {"ao_radius": 0.25}})";
    EXPECT_EQ(run_study(scene, s).radius, 0.25f);
    s.radius = 0.125f;
    EXPECT_EQ(run_study(scene, s).radius, 0.125f) << "the option wins over the extras";
    fs::remove_all(dir);
}

class TinyStudy : public ::testing::Test {
protected:
    static void SetUpTestSuite() {
        // One folder per process: ctest runs each test of this suite as its own process, in parallel.
        dir_ = fs::path(OBSCURA_BINARY_DIR) / ("test_study_out." + std::to_string(::getpid()));
        fs::remove_all(dir_);
        Scene scene = load_scene("builtin:colonnade");
        StudySettings s;
        s.width = 64;
        s.height = 48;
        s.methods = {AoMethod::Gtao, AoMethod::Raytraced};
        s.samples = {4, 16};
        s.raytraced_samples = {4, 64};
        s.reference_samples = 256;
        s.runs = 2;
        s.out = dir_.string();
        s.progress = false;
        result_ = new StudyResult(run_study(scene, s));
    }
    static void TearDownTestSuite() {
        fs::remove_all(dir_);
        delete result_;
        result_ = nullptr;
    }
    static fs::path dir_;
    static StudyResult* result_;
};
fs::path TinyStudy::dir_;
StudyResult* TinyStudy::result_ = nullptr;

TEST_F(TinyStudy, WritesEveryFile) {
    ASSERT_EQ(result_->rows.size(), 4u);
    for (const char* f : {"study.csv", "study.json", "study.svg", "study.html", "reference.png", "reference.exr"}) {
        ASSERT_TRUE(fs::exists(dir_ / f)) << f;
        EXPECT_GT(fs::file_size(dir_ / f), 0u) << f;
    }
    for (const StudyRow& row : result_->rows)
        for (const std::string& f : {row.ao_png, row.error_png, row.error_exr}) {
            ASSERT_TRUE(fs::exists(dir_ / f)) << f;
            EXPECT_GT(fs::file_size(dir_ / f), 0u) << f;
        }
    // No temporaries left behind.
    for (const auto& e : fs::recursive_directory_iterator(dir_))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();

    std::string svg = slurp(dir_ / "study.svg");
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
    EXPECT_NE(svg.find("Pareto front"), std::string::npos);
    for (const char* m : {"gtao", "raytraced"}) EXPECT_NE(svg.find(m), std::string::npos) << m;

    // The page: the plot inline, every image by relative path, nothing fetched from a network.
    std::string html = slurp(dir_ / "study.html");
    EXPECT_NE(html.find("<svg"), std::string::npos);
    EXPECT_NE(html.find("src=\"reference.png\""), std::string::npos);
    for (const StudyRow& row : result_->rows) {
        EXPECT_NE(html.find("src=\"" + row.ao_png + "\""), std::string::npos) << row.ao_png;
        EXPECT_NE(html.find("src=\"" + row.error_png + "\""), std::string::npos) << row.error_png;
    }
    EXPECT_EQ(html.find("src=\"http"), std::string::npos);
    EXPECT_EQ(html.find("href=\"http"), std::string::npos);
    EXPECT_EQ(html.find("<script"), std::string::npos);
}

TEST_F(TinyStudy, CsvAndJsonRowsAgree) {
    auto csv = parse_csv(slurp(dir_ / "study.csv"));
    nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "study.json"));
    ASSERT_EQ(csv.size(), 1 + result_->rows.size());
    EXPECT_EQ(csv[0], (std::vector<std::string>{"method", "samples", "taps", "ms", "median_ms", "min_ms", "rmse", "mae", "bias", "over_0.1", "pixels", "pareto"}));
    ASSERT_EQ(j["rows"].size(), result_->rows.size());
    EXPECT_EQ(j["reference"]["samples"].get<int>(), 256);
    EXPECT_GT(j["reference"]["rms_stderr"].get<double>(), 0.0);
    EXPECT_EQ(j["width"].get<int>(), 64);
    auto close = [](double a, double b) { return std::fabs(a - b) <= 1e-8 * std::max(1.0, std::fabs(b)); };
    for (size_t i = 0; i < result_->rows.size(); ++i) {
        const auto& c = csv[i + 1];
        const nlohmann::json& r = j["rows"][i];
        ASSERT_EQ(c.size(), 12u);
        EXPECT_EQ(c[0], r["method"].get<std::string>());
        EXPECT_EQ(std::stoi(c[1]), r["samples"].get<int>());
        EXPECT_EQ(std::stoi(c[2]), r["taps"].get<int>());
        EXPECT_TRUE(close(std::stod(c[3]), r["ms"].get<double>())) << c[3];
        EXPECT_TRUE(close(std::stod(c[4]), r["median_ms"].get<double>())) << c[4];
        EXPECT_TRUE(close(std::stod(c[5]), r["min_ms"].get<double>())) << c[5];
        EXPECT_TRUE(close(std::stod(c[6]), r["rmse"].get<double>())) << c[6];
        EXPECT_TRUE(close(std::stod(c[7]), r["mae"].get<double>())) << c[7];
        EXPECT_TRUE(close(std::stod(c[8]), r["bias"].get<double>())) << c[8];
        EXPECT_TRUE(close(std::stod(c[9]), r["over_0.1"].get<double>())) << c[9];
        EXPECT_EQ(std::stoull(c[10]), r["pixels"].get<uint64_t>());
        EXPECT_EQ(c[11] == "1", r["pareto"].get<bool>());
        // ms is the median of the runs by default, and the minimum is no more than it.
        EXPECT_EQ(r["ms"].get<double>(), r["median_ms"].get<double>());
        EXPECT_LE(r["min_ms"].get<double>(), r["median_ms"].get<double>());
        EXPECT_EQ(r["run_ms"].size(), 2u);
        EXPECT_EQ(r["pixels"].get<uint64_t>(), j["reference"]["covered_pixels"].get<uint64_t>());
    }
    EXPECT_EQ(csv[1][0], "gtao");
    EXPECT_EQ(csv[1][1], "4");
    EXPECT_EQ(csv[4][0], "raytraced");
    EXPECT_EQ(csv[4][1], "64");
}

TEST_F(TinyStudy, ErrorImagesHoldTheScoredError) {
    // The EXR's signed error, squared and averaged over the scored pixels, is the row's RMSE.
    for (const StudyRow& row : result_->rows) {
        ExrImage img = read_exr((dir_ / row.error_exr).string());
        ASSERT_EQ(img.width, 64);
        const std::vector<float>& e = img.channels.at("error");
        double sq = 0.0, sum = 0.0;
        for (float v : e) {
            sq += double(v) * double(v);
            sum += v;
        }
        EXPECT_NEAR(std::sqrt(sq / double(row.error.pixels)), row.error.rmse, 1e-6) << row.method << " " << row.samples;
        EXPECT_NEAR(sum / double(row.error.pixels), row.error.bias, 1e-6) << row.method << " " << row.samples;
    }
}

TEST_F(TinyStudy, RaytracedErrorShrinksAndParetoIsMarked) {
    const StudyRow& rt4 = result_->rows[2];
    const StudyRow& rt64 = result_->rows[3];
    ASSERT_EQ(rt4.method, "raytraced");
    ASSERT_EQ(rt4.samples, 4);
    ASSERT_EQ(rt64.samples, 64);
    EXPECT_EQ(rt64.taps, 64);
    EXPECT_LT(rt64.error.rmse, 0.5 * rt4.error.rmse);
    EXPECT_LT(rt64.error.mae, rt4.error.mae);
    EXPECT_LT(rt64.error.over, rt4.error.over);
    EXPECT_GT(rt4.error.rmse, 0.0);
    // The marks are exactly pareto_front over (ms, rmse).
    std::vector<CostError> pts;
    for (const StudyRow& row : result_->rows) pts.push_back({row.ms, row.error.rmse});
    std::vector<size_t> front = pareto_front(pts);
    for (size_t i = 0; i < result_->rows.size(); ++i)
        EXPECT_EQ(result_->rows[i].pareto, std::find(front.begin(), front.end(), i) != front.end()) << i;
    EXPECT_FALSE(front.empty());
    for (const StudyRow& row : result_->rows) {
        EXPECT_GT(row.ms, 0.0);
        EXPECT_EQ(row.run_ms.size(), 2u);
    }
}

// A caller's own estimator gets a row like a method's: zeros everywhere scores the reference's
// RMS over the covered pixels (computed here from reference.exr and the estimator's own view of
// the G-buffer), bias minus its mean; bad names are refused before anything renders.
TEST(StudyCustom, ZerosScoreTheReferencesRms) {
    const fs::path dir = fs::path(OBSCURA_BINARY_DIR) / ("test_study_custom." + std::to_string(::getpid()));
    fs::remove_all(dir);
    Scene scene = load_scene("builtin:cornell");
    StudySettings s;
    s.width = 40;
    s.height = 30;
    s.methods = {};
    s.reference_samples = 16;
    s.runs = 2;
    s.out = dir.string();
    s.progress = false;
    std::vector<uint8_t> covered;
    int calls = 0;
    s.custom.push_back({"zeros", [&](const GBuffer& gb, const View& view, float radius) {
                            ++calls;
                            EXPECT_EQ(view.width, 40);
                            EXPECT_EQ(radius, AoSettings{}.radius);
                            covered.assign(size_t(gb.width) * gb.height, 0);
                            for (size_t i = 0; i < covered.size(); ++i) covered[i] = gb.covered(i);
                            return Plane<float>(gb.width, gb.height, 0.0f);
                        }});
    StudyResult r = run_study(scene, s);
    ASSERT_EQ(r.rows.size(), 1u);
    EXPECT_EQ(calls, 3);  // one warm-up and two timed runs
    EXPECT_EQ(r.rows[0].method, "zeros");
    EXPECT_EQ(r.rows[0].run_ms.size(), 2u);
    ExrImage ref = read_exr((dir / "reference.exr").string());
    double sum = 0.0, sum_sq = 0.0;
    uint64_t n = 0;
    for (size_t i = 0; i < covered.size(); ++i) {
        if (!covered[i]) continue;
        const double o = ref.channels.at("AO")[i];
        sum += o;
        sum_sq += o * o;
        ++n;
    }
    ASSERT_GT(n, 0u);
    EXPECT_EQ(r.rows[0].error.pixels, n);
    EXPECT_NEAR(r.rows[0].error.rmse, std::sqrt(sum_sq / double(n)), 1e-12);
    EXPECT_NEAR(r.rows[0].error.bias, -sum / double(n), 1e-12);
    EXPECT_TRUE(fs::exists(dir / "runs" / "zeros-0.ao.png"));

    s.custom[0].name = "gtao";
    EXPECT_THROW(run_study(scene, s), UsageError);
    s.custom[0].name = "../up";
    EXPECT_THROW(run_study(scene, s), UsageError);
    fs::remove_all(dir);
}
