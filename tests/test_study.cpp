// obscura study: the error metrics and Pareto front against hand-computed values, and a tiny
// study end to end (every file written, CSV and JSON agreeing, the raytraced error shrinking).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <optional>
#include <tbb/task_arena.h>
#include <unistd.h>

#include "apps/cli/study_command.h"
#include "core/image_io.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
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
    // The first twelve columns are the ones before variants existed; the variant and axis follow.
    EXPECT_EQ(csv[0], (std::vector<std::string>{"method", "samples", "taps", "ms", "median_ms", "min_ms", "rmse", "mae", "bias", "over_0.1",
                                                "pixels", "pareto", "variant", "axis"}));
    ASSERT_EQ(j["rows"].size(), result_->rows.size());
    EXPECT_EQ(j["reference"]["samples"].get<int>(), 256);
    EXPECT_GT(j["reference"]["rms_stderr"].get<double>(), 0.0);
    EXPECT_EQ(j["width"].get<int>(), 64);
    auto close = [](double a, double b) { return std::fabs(a - b) <= 1e-8 * std::max(1.0, std::fabs(b)); };
    for (size_t i = 0; i < result_->rows.size(); ++i) {
        const auto& c = csv[i + 1];
        const nlohmann::json& r = j["rows"][i];
        ASSERT_GE(c.size(), 12u);  // a baseline row's empty variant and axis leave no trailing cell to getline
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
        EXPECT_EQ(r["variant"].get<std::string>(), "");  // no axes: every row is the baseline
        // The outlier budget's figure under its own name, and the bias, as the row holds them.
        EXPECT_EQ(r["outliers"].get<double>(), result_->rows[i].error.over);
        EXPECT_EQ(r["bias"].get<double>(), result_->rows[i].error.bias);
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
                            EXPECT_EQ(radius, scene_fitted_ao_radius(scene)) << "the radius render would take: the scene-fitted default";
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

// The budget table from hand-made rows: the expected choice per budget is found here by scanning
// the rows the obvious way (every row within the budget, the least ms, the first of equals).
TEST(StudyBudgets, CheapestRowWithinEachBudget) {
    auto row = [](const char* m, int samples, double ms, double rmse, const char* variant = "") {
        StudyRow r;
        r.method = m;
        r.samples = samples;
        r.ms = ms;
        r.error.rmse = rmse;
        r.variant = variant;
        return r;
    };
    const std::vector<StudyRow> rows = {row("crytek", 4, 1.0, 0.16),          row("gtao", 4, 3.0, 0.09),
                                        row("gtao", 4, 2.0, 0.12, "blur=0"), row("hbao", 8, 3.0, 0.05),
                                        row("raytraced", 16, 40.0, 0.03),     row("raytraced", 64, 150.0, 0.015),
                                        row("raytraced", 32, 40.0, 0.025),    row("nan", 1, std::nan(""), 0.0)};
    const std::vector<BudgetChoice> t = budget_table(rows);
    ASSERT_EQ(t.size(), kStudyBudgets.size());
    for (size_t b = 0; b < t.size(); ++b) {
        std::optional<size_t> best;
        for (size_t i = 0; i < rows.size(); ++i)
            if (std::isfinite(rows[i].ms) && rows[i].error.rmse <= kStudyBudgets[b] && (!best || rows[i].ms < rows[*best].ms)) best = i;
        EXPECT_EQ(t[b].budget, kStudyBudgets[b]);
        EXPECT_EQ(t[b].row, best) << "budget " << kStudyBudgets[b];
    }
    // And the values themselves, so the scan above cannot share a mistake with budget_table.
    EXPECT_EQ(t[0].row, std::optional<size_t>(2));  // 0.15: gtao 4 blur=0 at 2 ms (crytek is over)
    EXPECT_EQ(t[1].row, std::optional<size_t>(1));  // 0.10: gtao 4 at 3 ms, before hbao 8 at 3 ms
    EXPECT_EQ(t[2].row, std::optional<size_t>(3));  // 0.06: hbao 8
    EXPECT_EQ(t[3].row, std::optional<size_t>(4));  // 0.04: raytraced 16, the first of the two at 40 ms
    EXPECT_EQ(t[4].row, std::optional<size_t>(5));  // 0.02: raytraced 64
    EXPECT_FALSE(t[5].row.has_value());             // 0.01: no finite-time row reaches it
    EXPECT_EQ(study_row_label(rows[2]), "gtao 4 (blur=0)");

    StudyResult r;
    r.scene = "hand";
    r.rows = rows;
    const std::string md = study_budget_markdown(r);
    EXPECT_NE(md.find("| 0.15 | gtao 4 (blur=0) | 2.00 |"), std::string::npos) << md;
    EXPECT_NE(md.find("| 0.01 | none |"), std::string::npos) << md;
    nlohmann::json j = nlohmann::json::parse(study_json(r));
    ASSERT_EQ(j["budgets"].size(), kStudyBudgets.size());
    EXPECT_EQ(j["budgets"][1]["label"], "gtao 4");
    EXPECT_EQ(j["budgets"][1]["row"], 1);
    EXPECT_TRUE(j["budgets"][5]["row"].is_null());
    EXPECT_EQ(j["budgets"][5]["label"], "none");
    EXPECT_NE(study_budget_text(r).find("none"), std::string::npos);
    EXPECT_NE(study_html(r, "").find("gtao 4 (blur=0)"), std::string::npos);
}

TEST(StudyAxes, RegistryAndCommandLine) {
    // Every axis has variants with a function, labelled under their axis; the fast ones are the default.
    std::vector<std::string> fast;
    for (const StudyAxis& a : study_axes()) {
        EXPECT_FALSE(a.variants.empty()) << a.name;
        for (const StudyVariant& v : a.variants) {
            EXPECT_EQ(v.axis, a.name);
            EXPECT_TRUE(bool(v.apply)) << v.name;
        }
        if (a.fast) fast.push_back(a.name);
    }
    EXPECT_EQ(default_study_axes(), fast);
    EXPECT_EQ(parse_study_command({}).settings.variants.size(), study_variants(fast).size());
    EXPECT_TRUE(parse_study_command({"--axes", "none"}).settings.variants.empty());
    const auto sp = parse_study_command({"--axes", "step_power,step_power"}).settings.variants;
    ASSERT_EQ(sp.size(), 2u);  // the axis once
    EXPECT_EQ(sp[0].name, "step_power=2");
    size_t all = 0;
    for (const StudyAxis& a : study_axes()) all += a.variants.size();
    EXPECT_EQ(parse_study_command({"--axes", "all"}).settings.variants.size(), all);
    EXPECT_THROW(parse_study_command({"--axes", "bogus"}), UsageError);
    EXPECT_THROW(parse_study_command({"--axes", ","}), UsageError);
    EXPECT_THROW(parse_study_command({"builtin:cornell", "--all-scenes"}), UsageError);
    EXPECT_TRUE(parse_study_command({"--all-scenes", "--budget-markdown"}).all_scenes);
    EXPECT_NE(study_help().find("--axes"), std::string::npos);
    EXPECT_NE(study_help().find("step_power"), std::string::npos);
}

namespace {
// A tiny study of gtao at 4 samples on the colonnade, with the given variants, in an arena of `threads`.
StudyResult tiny_variant_study(const Scene& scene, const fs::path& dir, std::vector<StudyVariant> variants, int threads) {
    StudySettings s;
    s.width = 48;
    s.height = 32;
    s.methods = {AoMethod::Gtao, AoMethod::Raytraced};
    s.samples = {4};
    s.raytraced_samples = {2};
    s.reference_samples = 16;
    s.runs = 1;
    s.out = dir.string();
    s.progress = false;
    s.variants = std::move(variants);
    StudyResult r;
    tbb::task_arena(threads).execute([&] { r = run_study(scene, s); });
    return r;
}
}  // namespace

// A variant row renders what a Frame with the setting it names renders (read back from the row's
// EXR, bit for bit); the baseline rows are those of a study without variants; any thread count.
TEST(StudyAxes, VariantRowsApplyTheirSettingAndLeaveTheBaseline) {
    const fs::path dir = fs::path(OBSCURA_BINARY_DIR) / ("test_study_variants." + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene scene = load_scene("builtin:colonnade");
    const StudyResult plain = tiny_variant_study(scene, dir / "plain", {}, 3);
    const std::vector<StudyVariant> variants = study_variants({"step_power"});
    const StudyResult with = tiny_variant_study(scene, dir / "with", variants, 3);
    const StudyResult with1 = tiny_variant_study(scene, dir / "with1", variants, 1);
    // Baseline: gtao 4, raytraced 2; then step_power=2 and =3 on gtao only (raytraced has no steps).
    ASSERT_EQ(plain.rows.size(), 2u);
    ASSERT_EQ(with.rows.size(), 4u);
    for (size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(with.rows[i].variant, "");
        EXPECT_EQ(with.rows[i].method, plain.rows[i].method);
        EXPECT_EQ(with.rows[i].error.rmse, plain.rows[i].error.rmse) << i;
        EXPECT_EQ(with.rows[i].error.bias, plain.rows[i].error.bias) << i;
        EXPECT_EQ(with.rows[i].error.over, plain.rows[i].error.over) << i;
    }
    for (size_t i = 0; i < with.rows.size(); ++i) {
        EXPECT_EQ(with.rows[i].error.rmse, with1.rows[i].error.rmse) << "thread count changed row " << i;
        EXPECT_EQ(with.rows[i].error.bias, with1.rows[i].error.bias) << i;
    }
    const float powers[2] = {2.0f, 3.0f};
    for (size_t k = 0; k < 2; ++k) {
        const StudyRow& row = with.rows[2 + k];
        EXPECT_EQ(row.method, "gtao");
        EXPECT_EQ(row.axis, "step_power");
        EXPECT_EQ(row.variant, variants[k].name);
        // The frame the variant says: the study's base settings with gtao 4 and that step power.
        FrameSettings fs;
        fs.width = 48;
        fs.height = 32;
        fs.ao.radius = with.radius;
        fs.ao.method = AoMethod::Gtao;
        fs.ao.samples = 4;
        fs.ao.step_power = powers[k];
        fs.buffers = {"AO"};
        Frame f(scene, fs);
        f.render();
        const ExrImage img = read_exr((dir / "with" / row.error_exr).string());
        const std::vector<float>& ao = img.channels.at("AO");
        ASSERT_EQ(ao.size(), f.ao.ao.data.size());
        size_t differ_from_baseline = 0;
        const ExrImage base = read_exr((dir / "with" / with.rows[0].error_exr).string());
        for (size_t i = 0; i < ao.size(); ++i) {
            ASSERT_EQ(ao[i], f.ao.ao.data[i]) << "pixel " << i;
            differ_from_baseline += ao[i] != base.channels.at("AO")[i] ? 1 : 0;
        }
        EXPECT_GT(differ_from_baseline, 0u) << "step_power=" << powers[k] << " changed nothing";
    }
    // The variant's rows are labelled in the csv, and their images carry the variant in the name.
    const std::string csv = slurp(dir / "with" / "study.csv");
    EXPECT_NE(csv.find(",step_power=2,step_power\n"), std::string::npos) << csv;
    EXPECT_NE(with.rows[2].ao_png.find("step_power2"), std::string::npos);
    fs::remove_all(dir);
}

// Rows of a pass whose ray count varies per pixel carry it: each adaptive row's mean rays per pixel
// is the mean of AO.rays over the covered pixels of the frame the row names (rendered here), it
// grows as the target error falls, and the row has its image; the uniform row has neither.
TEST(StudyAxes, AdaptiveRowsReportTheirRaysPerPixel) {
    const fs::path dir = fs::path(OBSCURA_BINARY_DIR) / ("test_study_rays." + std::to_string(::getpid()));
    fs::remove_all(dir);
    const Scene scene = load_scene("builtin:cornell");
    StudySettings s;
    s.width = 48;
    s.height = 32;
    s.methods = {AoMethod::Raytraced};
    s.raytraced_samples = {32};
    s.reference_samples = 64;
    s.runs = 1;
    s.out = dir.string();
    s.progress = false;
    s.variants = study_variants({"adaptive"});
    const StudyResult r = run_study(scene, s);
    ASSERT_EQ(r.rows.size(), 4u);  // uniform 32, then E = 0.04, 0.02, 0.01
    EXPECT_EQ(r.rows[0].mean_rays, 0.0);
    EXPECT_TRUE(r.rows[0].rays_png.empty());
    const float targets[3] = {0.04f, 0.02f, 0.01f};
    double previous = 0.0;
    for (int k = 0; k < 3; ++k) {
        const StudyRow& row = r.rows[size_t(1 + k)];
        FrameSettings fs;
        fs.width = 48;
        fs.height = 32;
        fs.ao.radius = r.radius;
        fs.ao.method = AoMethod::Raytraced;
        fs.ao.samples = 32;
        fs.ao.target_error = targets[k];
        fs.buffers = {"AO"};
        Frame f(scene, fs);
        f.render();
        double sum = 0.0;
        uint64_t covered = 0;
        for (size_t i = 0; i < f.ao_rays.data.size(); ++i)
            if (f.gb.covered(i)) {
                sum += double(f.ao_rays.data[i]);
                ++covered;
            }
        ASSERT_GT(covered, 0u);
        EXPECT_EQ(row.mean_rays, sum / double(covered)) << row.variant;
        EXPECT_GE(row.mean_rays, 32.0) << row.variant;
        EXPECT_GE(row.mean_rays, previous) << row.variant << ": a smaller target took fewer rays";
        previous = row.mean_rays;
        EXPECT_TRUE(fs::exists(dir / row.rays_png)) << row.rays_png;
    }
    EXPECT_GT(r.rows[3].mean_rays, r.rows[1].mean_rays) << "E = 0.01 should trace more than E = 0.04 on the Cornell box";
    fs::remove_all(dir);
}

// --all-scenes on two tiny scenes: one study folder each and one index page linking both.
TEST(StudyAllScenes, OnePageLinksEveryScene) {
    const fs::path dir = fs::path(OBSCURA_BINARY_DIR) / ("test_study_all." + std::to_string(::getpid()));
    fs::remove_all(dir);
    StudySettings s;
    s.width = 24;
    s.height = 16;
    s.methods = {AoMethod::Gtao};
    s.samples = {4};
    s.reference_samples = 8;
    s.runs = 1;
    s.out = dir.string();
    s.progress = false;
    const std::vector<StudyScene> scenes = {{"builtin:cornell", "cornell", true},
                                            {"builtin:spheres", "spheres", true},
                                            {"no/such/file.gltf", "missing", false}};
    const StudyAllResult all = run_study_all(scenes, s);
    ASSERT_EQ(all.results.size(), 2u);
    EXPECT_EQ(all.skipped, (std::vector<std::string>{"no/such/file.gltf"}));
    const std::string html = slurp(dir / "index.html");
    for (const char* slug : {"cornell", "spheres"}) {
        EXPECT_NE(html.find(std::string("href=\"") + slug + "/study.html\""), std::string::npos) << slug;
        EXPECT_TRUE(fs::exists(dir / slug / "study.html")) << slug;
        EXPECT_TRUE(fs::exists(dir / slug / "study.json")) << slug;
    }
    EXPECT_FALSE(fs::exists(dir / "missing"));
    EXPECT_NE(html.find("no/such/file.gltf"), std::string::npos) << "the skipped scene is named";
    // The combined table: one row per budget; each scene's cell is its own budget table's choice.
    const std::string md = slurp(dir / "budgets.md");
    EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), long(2 + kStudyBudgets.size()));
    for (size_t i = 0; i < 2; ++i) {
        const std::vector<BudgetChoice> t = budget_table(all.results[i].rows);
        for (const BudgetChoice& c : t)
            if (c.row) {
                EXPECT_NE(md.find(study_row_label(all.results[i].rows[*c.row])), std::string::npos);
            }
    }
    nlohmann::json j = nlohmann::json::parse(slurp(dir / "index.json"));
    ASSERT_EQ(j["scenes"].size(), 2u);
    EXPECT_EQ(j["scenes"][1]["page"], "spheres/study.html");
    fs::remove_all(dir);
}

// The shared scenes of --all-scenes are ../shared's files: absent ones are skipped by the command,
// but here (under OBSCURA_REQUIRE_SHARED) a missing one fails.
TEST(StudyAllScenes, SharedScenesArePresent) {
    OBSCURA_REQUIRE_SHARED();
    size_t shared = 0;
    for (const StudyScene& sc : study_all_scenes(obscura::testing::shared_dir())) {
        if (sc.spec.rfind("builtin:", 0) == 0) continue;
        ++shared;
        OBSCURA_REQUIRE_SHARED_PATH(fs::path(sc.spec));
        EXPECT_TRUE(sc.present) << sc.spec;
    }
    EXPECT_GE(shared, 2u);
}
