// obscura study: error against time for every AO method and sample count (see study.h).
#include "study/study.h"

#include <tbb/task_arena.h>

#include <algorithm>
#include <cctype>
#include <optional>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/file_io.h"
#include "core/image_io.h"
#include "core/timer.h"
#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura {

AoErrorMetrics ao_error_metrics(const Plane<float>& estimate, const Plane<float>& reference,
                                const std::vector<uint8_t>& mask, float threshold) {
    const size_t n = size_t(reference.width) * size_t(reference.height);
    if (estimate.width != reference.width || estimate.height != reference.height || estimate.data.size() != n ||
        reference.data.size() != n || mask.size() != n)
        throw Error("study: AO planes of different sizes (" + std::to_string(estimate.width) + "x" +
                    std::to_string(estimate.height) + " against " + std::to_string(reference.width) + "x" +
                    std::to_string(reference.height) + ", mask of " + std::to_string(mask.size()) + ")");
    double sum = 0.0, sum_abs = 0.0, sum_sq = 0.0;
    uint64_t count = 0, over = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!mask[i]) continue;
        const double e = double(estimate.data[i]) - double(reference.data[i]);
        sum += e;
        sum_abs += std::fabs(e);
        sum_sq += e * e;
        over += std::fabs(e) > double(threshold) ? 1 : 0;
        ++count;
    }
    AoErrorMetrics m;
    m.pixels = count;
    if (count == 0) return m;
    const double c = double(count);
    m.rmse = std::sqrt(sum_sq / c);
    m.mae = sum_abs / c;
    m.bias = sum / c;
    m.over = double(over) / c;
    return m;
}

std::vector<size_t> pareto_front(const std::vector<CostError>& points) {
    std::vector<size_t> order;
    for (size_t i = 0; i < points.size(); ++i)
        if (std::isfinite(points[i].cost) && std::isfinite(points[i].error)) order.push_back(i);
    // Increasing cost, then increasing error, then index: a sweep keeps each point whose error is
    // strictly below every cheaper-or-equal point's.
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        if (points[a].cost != points[b].cost) return points[a].cost < points[b].cost;
        return points[a].error < points[b].error;
    });
    std::vector<size_t> front;
    double best = std::numeric_limits<double>::infinity();
    for (size_t i : order) {
        if (points[i].error < best) {
            front.push_back(i);
            best = points[i].error;
        }
    }
    return front;
}

void diverging_colour(float t, uint8_t rgb[3]) {
    // Moreland (2009), "Diverging Color Maps for Scientific Visualization", cool-warm, 9 points.
    static const uint8_t table[9][3] = {{59, 76, 192},   {98, 130, 234},  {141, 176, 254}, {184, 208, 249}, {221, 221, 221},
                                        {245, 196, 173}, {244, 154, 123}, {222, 96, 77},   {180, 4, 38}};
    if (!std::isfinite(t)) t = 0.5f;
    t = std::clamp(t, 0.0f, 1.0f) * 8.0f;
    int k = std::min(7, int(t));
    float f = t - float(k);
    for (int c = 0; c < 3; ++c)
        rgb[c] = uint8_t(std::lround(float(table[k][c]) * (1.0f - f) + float(table[k + 1][c]) * f));
}

namespace {
std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}
std::string num(double v) { return fmt("%.9g", v); }

std::string html_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '&') o += "&amp;";
        else if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '"') o += "&quot;";
        else o += c;
    }
    return o;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// A copy, not a pointer: FrameGraph::stats() returns a temporary, so a pointer into it would
// dangle at the end of the full expression (AddressSanitizer caught exactly that).
std::optional<PassStats> find_pass(const std::vector<PassStats>& stats, const std::string& name) {
    for (const PassStats& p : stats)
        if (p.name == name) return p;
    return std::nullopt;
}

// 1 - O as grey (open = white), background black.
void write_ao_png(const std::string& path, const Plane<float>& ao, const std::vector<uint8_t>& mask) {
    std::vector<uint8_t> px(ao.data.size() * 3, 0);
    for (size_t i = 0; i < ao.data.size(); ++i) {
        if (!mask[i]) continue;
        float v = std::clamp(1.0f - ao.data[i], 0.0f, 1.0f);
        uint8_t g = uint8_t(std::lround(v * 255.0f));
        px[3 * i] = px[3 * i + 1] = px[3 * i + 2] = g;
    }
    write_png(path, ao.width, ao.height, 3, px);
}

// Signed error E - R through the diverging map over [-range, range], background black; and the EXR.
void write_error_images(const std::string& png, const std::string& exr, const Plane<float>& est, const Plane<float>& ref,
                        const std::vector<uint8_t>& mask) {
    std::vector<uint8_t> px(est.data.size() * 3, 0);
    std::vector<float> err(est.data.size(), 0.0f);
    for (size_t i = 0; i < est.data.size(); ++i) {
        if (!mask[i]) continue;
        err[i] = est.data[i] - ref.data[i];
        diverging_colour(0.5f + 0.5f * err[i] / kErrorImageRange, &px[3 * i]);
    }
    write_png(png, est.width, est.height, 3, px);
    write_exr(exr, est.width, est.height, {{"error", ExrType::Float, err.data()}, {"AO", ExrType::Float, est.data.data()}},
              {{"obscura:error", "estimate AO minus reference AO; 0 where nothing is drawn"}});
}

// A custom estimator's name becomes a row's method and the stem of its images.
void check_custom_name(const std::vector<CustomEstimator>& custom, size_t i) {
    const std::string& name = custom[i].name;
    const bool safe = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
    });
    if (!safe) throw StudyUsageError("study: custom estimator name '" + name + "' must be letters, digits, '-' or '_'");
    bool builtin = true;
    try {
        parse_ao_method(name);
    } catch (const Error&) {
        builtin = false;
    }
    if (builtin) throw StudyUsageError("study: custom estimator name '" + name + "' is a built-in method's");
    if (!custom[i].estimate) throw StudyUsageError("study: custom estimator '" + name + "' has no function");
    for (size_t j = 0; j < i; ++j)
        if (custom[j].name == name) throw StudyUsageError("study: two custom estimators named '" + name + "'");
}

// What a custom estimator returned must be an AO plane of the study's size, finite where scored
// (a caller's mistake, like a bad option: the Python module raises ValueError for it).
void check_custom_estimate(const std::string& name, const Plane<float>& ao, int width, int height, const std::vector<uint8_t>& mask) {
    if (ao.width != width || ao.height != height || ao.data.size() != size_t(width) * size_t(height))
        throw StudyUsageError("study: custom estimator '" + name + "' returned a " + std::to_string(ao.width) + "x" +
                    std::to_string(ao.height) + " plane for a " + std::to_string(width) + "x" + std::to_string(height) + " study");
    for (size_t i = 0; i < ao.data.size(); ++i)
        if (mask[i] && !std::isfinite(ao.data[i]))
            throw StudyUsageError("study: custom estimator '" + name + "' returned a non-finite value at pixel (" +
                        std::to_string(i % size_t(width)) + ", " + std::to_string(i / size_t(width)) + ")");
}
}  // namespace

StudyResult run_study(const Scene& scene, const StudySettings& s) {
    if (s.methods.empty() && s.custom.empty()) throw Error("study: no methods");
    for (size_t i = 0; i < s.custom.size(); ++i) check_custom_name(s.custom, i);
    if (s.runs < 1) throw Error("study: runs must be at least 1");
    if (s.reference_samples < 1) throw Error("study: reference samples must be at least 1");
    ensure_output_dir(s.out);
    ensure_output_dir(s.out + "/runs");
    Stopwatch total;

    StudyResult r;
    r.scene = scene.name;
    r.width = s.width;
    r.height = s.height;
    r.runs = s.runs;
    r.timing_min = s.timing_min;
    r.threads = tbb::this_task_arena::max_concurrency();
    float radius = s.radius;
    if (!(radius >= 0.f)) {
        radius = AoSettings{}.radius;
        nlohmann::json extras = nlohmann::json::parse(scene.extras_json.empty() ? "{}" : scene.extras_json, nullptr, false);
        if (extras.is_object() && extras.contains("obscura") && extras["obscura"].is_object() &&
            extras["obscura"].contains("ao_radius") && extras["obscura"]["ao_radius"].is_number())
            radius = extras["obscura"]["ao_radius"].get<float>();
    }
    r.radius = radius;

    FrameSettings base;
    base.width = s.width;
    base.height = s.height;
    base.camera = s.camera;
    base.ao.radius = radius;

    // The reference.
    FrameSettings rs = base;
    rs.ao.method = AoMethod::Raytraced;
    rs.ao.samples = s.reference_samples;
    rs.buffers = {"AO", "AO.stderr"};
    Frame ref(scene, rs);
    if (s.progress)
        std::fprintf(stderr, "obscura study: %s, %zu triangles, %dx%d, radius %g, %d threads; reference: raytraced, %d samples...\n",
                     scene.name.c_str(), scene.triangle_count(), s.width, s.height, double(radius), r.threads, s.reference_samples);
    ref.render();
    const size_t n = size_t(s.width) * size_t(s.height);
    std::vector<uint8_t> mask(n, 0);
    double sum_se = 0.0, sum_se2 = 0.0, max_se = 0.0, sum_ao = 0.0;
    uint64_t covered = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!ref.gb.covered(i)) continue;
        mask[i] = 1;
        ++covered;
        double se = ref.ao_stderr.data[i];
        sum_se += se;
        sum_se2 += se * se;
        max_se = std::max(max_se, se);
        sum_ao += ref.ao.ao.data[i];
    }
    if (covered == 0) throw Error(scene.name + ": the study's view covers no pixel (nothing to score)");
    {
        std::optional<PassStats> p = find_pass(ref.graph.stats(), "ao.raytraced");
        r.reference.ms = p ? p->ms : 0.0;
    }
    r.reference.samples = s.reference_samples;
    r.reference.covered = covered;
    r.reference.pixels = n;
    r.reference.mean_stderr = sum_se / double(covered);
    r.reference.rms_stderr = std::sqrt(sum_se2 / double(covered));
    r.reference.max_stderr = max_se;
    r.reference.mean_ao = sum_ao / double(covered);
    write_ao_png(s.out + "/reference.png", ref.ao.ao, mask);
    write_exr(s.out + "/reference.exr", s.width, s.height,
              {{"AO", ExrType::Float, ref.ao.ao.data.data()}, {"AO.stderr", ExrType::Float, ref.ao_stderr.data.data()}});
    if (s.progress)
        std::fprintf(stderr, "obscura study: reference %.0f ms (BVH build included), mean O %.4f, RMS standard error %.5f over %llu pixels\n",
                     r.reference.ms, r.reference.mean_ao, r.reference.rms_stderr, (unsigned long long)covered);

    // The sweep.
    size_t total_rows = s.custom.size();
    for (AoMethod m : s.methods) total_rows += (m == AoMethod::Raytraced ? s.raytraced_samples : s.samples).size();
    size_t row_index = 0;
    // A row's timing statistic, error, images and progress line, from its runs and its AO plane.
    auto finish_row = [&](StudyRow& row, const Plane<float>& estimate) {
        row.median_ms = median(row.run_ms);
        row.min_ms = *std::min_element(row.run_ms.begin(), row.run_ms.end());
        row.ms = s.timing_min ? row.min_ms : row.median_ms;
        row.error = ao_error_metrics(estimate, ref.ao.ao, mask);
        const std::string stem = "runs/" + row.method + "-" + std::to_string(row.samples);
        row.ao_png = stem + ".ao.png";
        row.error_png = stem + ".error.png";
        row.error_exr = stem + ".error.exr";
        write_ao_png(s.out + "/" + row.ao_png, estimate, mask);
        write_error_images(s.out + "/" + row.error_png, s.out + "/" + row.error_exr, estimate, ref.ao.ao, mask);
        if (s.progress)
            std::fprintf(stderr, "[%2zu/%zu] %-10s %4d samples (%4d taps): %9.2f ms  RMSE %.4f  MAE %.4f  bias %+.4f  >0.1 %5.1f%%\n",
                         row_index, total_rows, row.method.c_str(), row.samples, row.taps, row.ms, row.error.rmse,
                         row.error.mae, row.error.bias, 100.0 * row.error.over);
    };
    for (AoMethod m : s.methods) {
        if (m == AoMethod::None) throw Error("study: 'none' is not a method to study");
        const std::vector<int>& counts = m == AoMethod::Raytraced ? s.raytraced_samples : s.samples;
        for (int samples : counts) {
            ++row_index;
            FrameSettings fs = base;
            fs.ao.method = m;
            fs.ao.samples = samples;
            fs.buffers = {"AO"};
            Frame f(scene, fs);
            const std::string pass = std::string("ao.") + ao_method_name(m);
            StudyRow row;
            row.method = ao_method_name(m);
            row.samples = samples;
            // One untimed warm-up (first-touch allocation; the raytraced pass builds its BVH on
            // the first run), then the timed runs.
            for (int run = 0; run <= s.runs; ++run) {
                f.render();
                std::optional<PassStats> p = find_pass(f.graph.stats(), pass);
                if (!p) throw Error("study: the frame ran no " + pass + " pass");
                if (run == 0) {
                    auto it = p->counters.find("samples_per_pixel");
                    row.taps = it != p->counters.end() ? int(it->second.integer) : samples;
                    continue;
                }
                row.run_ms.push_back(p->ms);
            }
            finish_row(row, f.ao.ao);
            r.rows.push_back(std::move(row));
        }
    }
    for (const CustomEstimator& c : s.custom) {
        ++row_index;
        StudyRow row;
        row.method = c.name;
        Plane<float> ao;
        for (int run = 0; run <= s.runs; ++run) {  // one untimed warm-up, as for the methods
            Stopwatch call;
            ao = c.estimate(ref.gb, ref.view, radius);
            const double ms = call.ms();
            if (run > 0) row.run_ms.push_back(ms);
        }
        check_custom_estimate(c.name, ao, s.width, s.height, mask);
        finish_row(row, ao);
        r.rows.push_back(std::move(row));
    }

    std::vector<CostError> pts;
    for (const StudyRow& row : r.rows) pts.push_back({row.ms, row.error.rmse});
    for (size_t i : pareto_front(pts)) r.rows[i].pareto = true;

    std::string svg = study_svg(r);
    write_text_file(s.out + "/study.csv", study_csv(r));
    write_text_file(s.out + "/study.json", study_json(r));
    write_text_file(s.out + "/study.svg", svg);
    write_text_file(s.out + "/study.html", study_html(r, svg));
    if (s.progress)
        std::fprintf(stderr, "obscura study: wrote %s/study.csv, study.json, study.svg, study.html, reference.{png,exr}, runs/ (%.1f s)\n",
                     s.out.c_str(), total.ms() / 1000.0);
    return r;
}

std::string study_csv(const StudyResult& r) {
    std::string o = "method,samples,taps,ms,median_ms,min_ms,rmse,mae,bias,over_0.1,pixels,pareto\n";
    for (const StudyRow& row : r.rows)
        o += row.method + "," + std::to_string(row.samples) + "," + std::to_string(row.taps) + "," + num(row.ms) + "," + num(row.median_ms) + "," + num(row.min_ms) + "," +
             num(row.error.rmse) + "," + num(row.error.mae) + "," + num(row.error.bias) + "," + num(row.error.over) + "," +
             std::to_string(row.error.pixels) + "," + (row.pareto ? "1" : "0") + "\n";
    return o;
}

std::string study_json(const StudyResult& r) {
    nlohmann::json j;
    j["scene"] = r.scene;
    j["width"] = r.width;
    j["height"] = r.height;
    j["threads"] = r.threads;
    j["runs"] = r.runs;
    j["radius"] = r.radius;
    j["error_threshold"] = 0.1;
    j["error_image_range"] = kErrorImageRange;
    j["timing"] = std::string("ms: ") + (r.timing_min ? "minimum" : "median") +
                  " over runs of the AO pass alone (frame graph pass timing), after one untimed warm-up run";
    j["timing_statistic"] = r.timing_min ? "min" : "median";
    j["reference"] = {{"method", "raytraced"},
                      {"samples", r.reference.samples},
                      {"ms", r.reference.ms},
                      {"mean_ao", r.reference.mean_ao},
                      {"mean_stderr", r.reference.mean_stderr},
                      {"rms_stderr", r.reference.rms_stderr},
                      {"max_stderr", r.reference.max_stderr},
                      {"covered_pixels", r.reference.covered},
                      {"pixels", r.reference.pixels},
                      {"png", "reference.png"},
                      {"exr", "reference.exr"}};
    j["rows"] = nlohmann::json::array();
    for (const StudyRow& row : r.rows)
        j["rows"].push_back({{"method", row.method},
                             {"samples", row.samples},
                             {"taps", row.taps},
                             {"ms", row.ms},
                             {"median_ms", row.median_ms},
                             {"min_ms", row.min_ms},
                             {"run_ms", row.run_ms},
                             {"rmse", row.error.rmse},
                             {"mae", row.error.mae},
                             {"bias", row.error.bias},
                             {"over_0.1", row.error.over},
                             {"pixels", row.error.pixels},
                             {"pareto", row.pareto},
                             {"ao_png", row.ao_png},
                             {"error_png", row.error_png},
                             {"error_exr", row.error_exr}});
    return j.dump(2) + "\n";
}

namespace {
const char* method_colour(const std::string& m) {
    if (m == "crytek") return "#1f77b4";
    if (m == "hemisphere") return "#ff7f0e";
    if (m == "hbao") return "#2ca02c";
    if (m == "gtao") return "#d62728";
    if (m == "ssdo") return "#9467bd";
    if (m == "raytraced") return "#444444";
    return "#8c564b";
}

// log10 axis bounds: [lo, hi] widened by a fifth of a decade on each side.
void decade_bounds(double lo, double hi, double& a, double& b) {
    a = std::log10(lo) - 0.2;
    b = std::log10(hi) + 0.2;
    if (b - a < 1.0) {
        double c = 0.5 * (a + b);
        a = c - 0.5;
        b = c + 0.5;
    }
}
}  // namespace

std::string study_svg(const StudyResult& r) {
    const double W = 820, H = 520, L = 78, R = 170, T = 46, B = 58;
    const double pw = W - L - R, ph = H - T - B;
    double xlo = 1e300, xhi = 0, ylo = 1e300, yhi = 0;
    for (const StudyRow& row : r.rows) {
        if (row.ms > 0) { xlo = std::min(xlo, row.ms); xhi = std::max(xhi, row.ms); }
        if (row.error.rmse > 0) { ylo = std::min(ylo, row.error.rmse); yhi = std::max(yhi, row.error.rmse); }
    }
    if (r.reference.rms_stderr > 0) { ylo = std::min(ylo, r.reference.rms_stderr); yhi = std::max(yhi, r.reference.rms_stderr); }
    if (xhi <= 0) { xlo = 0.1; xhi = 1; }
    if (yhi <= 0) { ylo = 0.001; yhi = 0.1; }
    double xa, xb, ya, yb;
    decade_bounds(xlo, xhi, xa, xb);
    decade_bounds(ylo, yhi, ya, yb);
    auto X = [&](double ms) { return L + pw * (std::log10(std::max(ms, std::pow(10.0, xa))) - xa) / (xb - xa); };
    auto Y = [&](double e) { return T + ph * (1.0 - (std::log10(std::max(e, std::pow(10.0, ya))) - ya) / (yb - ya)); };
    auto f1 = [](double v) { return fmt("%.1f", v); };

    std::string o;
    o += "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + f1(W) + "\" height=\"" + f1(H) + "\" viewBox=\"0 0 " + f1(W) + " " + f1(H) +
         "\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"12\">\n";
    o += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    o += "<text x=\"" + f1(L) + "\" y=\"20\" font-size=\"15\" font-weight=\"bold\">AO error against time: " + html_escape(r.scene) + ", " +
         std::to_string(r.width) + "x" + std::to_string(r.height) + ", " + std::to_string(r.threads) + " threads</text>\n";
    o += "<text x=\"" + f1(L) + "\" y=\"36\" fill=\"#555\">RMSE against ray-traced reference (" + std::to_string(r.reference.samples) +
         " samples), AO pass " + (r.timing_min ? "minimum" : "median") + " of " + std::to_string(r.runs) + " runs, radius " + fmt("%g", r.radius) + "</text>\n";
    // Grid and ticks.
    o += "<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n";
    auto inside = [](double v, double a, double b) { return std::log10(v) >= a - 1e-9 && std::log10(v) <= b + 1e-9; };
    for (double d = std::floor(xa); d < xb; d += 1)
        for (int m = 1; m < 10; ++m) {
            double v = std::pow(10.0, d) * m;
            if (!inside(v, xa, xb)) continue;
            o += "<line x1=\"" + f1(X(v)) + "\" y1=\"" + f1(T) + "\" x2=\"" + f1(X(v)) + "\" y2=\"" + f1(T + ph) + "\"" +
                 (m == 1 ? " stroke=\"#c8c8c8\"" : "") + "/>\n";
        }
    for (double d = std::floor(ya); d < yb; d += 1)
        for (int m = 1; m < 10; ++m) {
            double v = std::pow(10.0, d) * m;
            if (!inside(v, ya, yb)) continue;
            o += "<line x1=\"" + f1(L) + "\" y1=\"" + f1(Y(v)) + "\" x2=\"" + f1(L + pw) + "\" y2=\"" + f1(Y(v)) + "\"" +
                 (m == 1 ? " stroke=\"#c8c8c8\"" : "") + "/>\n";
        }
    o += "</g>\n";
    o += "<rect x=\"" + f1(L) + "\" y=\"" + f1(T) + "\" width=\"" + f1(pw) + "\" height=\"" + f1(ph) + "\" fill=\"none\" stroke=\"#333\"/>\n";
    o += "<g fill=\"#333\">\n";
    for (double d = std::floor(xa); d < xb; d += 1)
        for (int m : {1, 2, 5}) {
            double v = std::pow(10.0, d) * m;
            if (inside(v, xa, xb))
                o += "<text x=\"" + f1(X(v)) + "\" y=\"" + f1(T + ph + 18) + "\" text-anchor=\"middle\">" + fmt("%g", v) + "</text>\n";
        }
    for (double d = std::floor(ya); d < yb; d += 1)
        for (int m : {1, 2, 5}) {
            double v = std::pow(10.0, d) * m;
            if (inside(v, ya, yb))
                o += "<text x=\"" + f1(L - 6) + "\" y=\"" + f1(Y(v) + 4) + "\" text-anchor=\"end\">" + fmt("%g", v) + "</text>\n";
        }
    o += "<text x=\"" + f1(L + pw / 2) + "\" y=\"" + f1(H - 16) + "\" text-anchor=\"middle\">AO pass time, ms (log)</text>\n";
    o += "<text transform=\"translate(20 " + f1(T + ph / 2) + ") rotate(-90)\" text-anchor=\"middle\">RMSE of O (log)</text>\n";
    o += "</g>\n";
    // The reference's own noise.
    if (r.reference.rms_stderr > 0) {
        double y = Y(r.reference.rms_stderr);
        o += "<line x1=\"" + f1(L) + "\" y1=\"" + f1(y) + "\" x2=\"" + f1(L + pw) + "\" y2=\"" + f1(y) +
             "\" stroke=\"#888\" stroke-dasharray=\"2 3\"/>\n";
        o += "<text x=\"" + f1(L + 4) + "\" y=\"" + f1(y - 4) + "\" fill=\"#666\" font-size=\"11\">reference RMS standard error " +
             fmt("%.4f", r.reference.rms_stderr) + "</text>\n";
    }
    // Pareto front: a staircase through the front's points.
    std::vector<const StudyRow*> front;
    for (const StudyRow& row : r.rows)
        if (row.pareto) front.push_back(&row);
    std::sort(front.begin(), front.end(), [](const StudyRow* a, const StudyRow* b) { return a->ms < b->ms; });
    if (!front.empty()) {
        std::string d = "M" + f1(X(front[0]->ms)) + " " + f1(Y(front[0]->error.rmse));
        for (size_t i = 1; i < front.size(); ++i)
            d += " H" + f1(X(front[i]->ms)) + " V" + f1(Y(front[i]->error.rmse));
        o += "<path d=\"" + d + "\" fill=\"none\" stroke=\"#f2b700\" stroke-width=\"7\" stroke-opacity=\"0.45\" stroke-linejoin=\"round\"/>\n";
        for (const StudyRow* row : front)
            o += "<circle cx=\"" + f1(X(row->ms)) + "\" cy=\"" + f1(Y(row->error.rmse)) +
                 "\" r=\"8\" fill=\"none\" stroke=\"#e0a800\" stroke-width=\"2.5\"/>\n";
    }
    // One curve per method.
    std::vector<std::string> methods;
    for (const StudyRow& row : r.rows)
        if (std::find(methods.begin(), methods.end(), row.method) == methods.end()) methods.push_back(row.method);
    for (const std::string& m : methods) {
        const char* c = method_colour(m);
        std::string pts;
        for (const StudyRow& row : r.rows)
            if (row.method == m) pts += f1(X(row.ms)) + "," + f1(Y(row.error.rmse)) + " ";
        o += "<g><title>" + m + "</title><polyline points=\"" + pts + "\" fill=\"none\" stroke=\"" + c + "\" stroke-width=\"2\"/>\n";
        for (const StudyRow& row : r.rows) {
            if (row.method != m) continue;
            double x = X(row.ms), y = Y(row.error.rmse);
            o += "<circle cx=\"" + f1(x) + "\" cy=\"" + f1(y) + "\" r=\"3.5\" fill=\"" + c + "\"><title>" + m + " " +
                 std::to_string(row.samples) + " samples: " + fmt("%.2f", row.ms) + " ms, RMSE " + fmt("%.4f", row.error.rmse) +
                 "</title></circle>\n";
            o += "<text x=\"" + f1(x + 5) + "\" y=\"" + f1(y - 5) + "\" font-size=\"9\" fill=\"" + c + "\">" +
                 std::to_string(row.samples) + "</text>\n";
        }
        o += "</g>\n";
    }
    // Legend.
    double ly = T + 8;
    for (const std::string& m : methods) {
        o += "<line x1=\"" + f1(L + pw + 16) + "\" y1=\"" + f1(ly) + "\" x2=\"" + f1(L + pw + 40) + "\" y2=\"" + f1(ly) +
             "\" stroke=\"" + method_colour(m) + "\" stroke-width=\"2\"/>\n";
        o += "<circle cx=\"" + f1(L + pw + 28) + "\" cy=\"" + f1(ly) + "\" r=\"3.5\" fill=\"" + method_colour(m) + "\"/>\n";
        o += "<text x=\"" + f1(L + pw + 46) + "\" y=\"" + f1(ly + 4) + "\">" + m + "</text>\n";
        ly += 20;
    }
    o += "<circle cx=\"" + f1(L + pw + 28) + "\" cy=\"" + f1(ly) + "\" r=\"8\" fill=\"none\" stroke=\"#e0a800\" stroke-width=\"2.5\"/>\n";
    o += "<text x=\"" + f1(L + pw + 46) + "\" y=\"" + f1(ly + 4) + "\">Pareto front</text>\n";
    ly += 20;
    o += "<text x=\"" + f1(L + pw + 16) + "\" y=\"" + f1(ly + 4) + "\" font-size=\"10\" fill=\"#555\">labels: samples</text>\n";
    o += "</svg>\n";
    return o;
}

std::string study_html(const StudyResult& r, const std::string& svg) {
    std::string o;
    o += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>obscura study: " + html_escape(r.scene) + "</title>\n";
    o += "<style>body{font-family:Helvetica,Arial,sans-serif;margin:24px;color:#222;max-width:1400px}"
         "table{border-collapse:collapse;font-size:13px}td,th{padding:3px 8px;border-bottom:1px solid #ddd;text-align:right}"
         "td:first-child,th:first-child{text-align:left}tr.front{background:#fff4cc}"
         ".runs{display:flex;flex-wrap:wrap;gap:14px}figure{margin:0}figcaption{font-size:12px;color:#444}"
         "img{image-rendering:pixelated;border:1px solid #ccc}.pair{display:flex;gap:4px}</style></head><body>\n";
    o += "<h1>AO study: " + html_escape(r.scene) + "</h1>\n";
    o += "<p>" + std::to_string(r.width) + "x" + std::to_string(r.height) + ", " + std::to_string(r.threads) + " threads, AO radius " +
         fmt("%g", r.radius) + ". Time: the AO pass alone, " + (r.timing_min ? "minimum" : "median") + " of " + std::to_string(r.runs) +
         " runs after one warm-up. Error: O estimate minus the ray-traced reference, over the " + std::to_string(r.reference.covered) +
         " covered pixels.</p>\n";
    o += "<div>" + svg + "</div>\n";
    o += "<h2>Reference</h2>\n<div class=\"pair\"><figure><img src=\"reference.png\" alt=\"reference AO\"><figcaption>raytraced, " +
         std::to_string(r.reference.samples) + " samples (shown as 1 &minus; O)</figcaption></figure></div>\n";
    o += "<p>Mean O " + fmt("%.4f", r.reference.mean_ao) + "; per-pixel standard error: mean " + fmt("%.5f", r.reference.mean_stderr) +
         ", RMS " + fmt("%.5f", r.reference.rms_stderr) + ", max " + fmt("%.5f", r.reference.max_stderr) +
         " (the independent-sample bound; the scrambled Sobol samples do better). " + fmt("%.0f", r.reference.ms) +
         " ms, BVH build included. A raytraced row with N samples uses the first N of the reference's own sample sequence, so "
         "its error against the reference slightly understates its error against the truth.</p>\n";
    o += "<h2>Table</h2>\n<table><tr><th>method</th><th>samples</th><th>taps</th><th>ms</th><th>RMSE</th><th>MAE</th><th>bias</th>"
         "<th>&gt;0.1</th><th>Pareto</th></tr>\n";
    for (const StudyRow& row : r.rows)
        o += std::string("<tr") + (row.pareto ? " class=\"front\"" : "") + "><td>" + row.method + "</td><td>" + std::to_string(row.samples) +
             "</td><td>" + std::to_string(row.taps) + "</td><td>" + fmt("%.2f", row.ms) + "</td><td>" + fmt("%.4f", row.error.rmse) +
             "</td><td>" + fmt("%.4f", row.error.mae) + "</td><td>" + fmt("%+.4f", row.error.bias) + "</td><td>" +
             fmt("%.1f%%", 100.0 * row.error.over) + "</td><td>" + (row.pareto ? "&#9733;" : "") + "</td></tr>\n";
    o += "</table>\n";
    // Colour bar for the error images.
    o += "<h2>Each run: AO (1 &minus; O) and signed error</h2>\n<p>Error colour map (Moreland cool-warm), background black:</p>\n";
    o += "<svg width=\"420\" height=\"40\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"11\"><defs><linearGradient id=\"cw\">";
    for (int k = 0; k <= 8; ++k) {
        uint8_t c[3];
        diverging_colour(float(k) / 8.0f, c);
        char stop[96];
        std::snprintf(stop, sizeof stop, "<stop offset=\"%d%%\" stop-color=\"rgb(%d,%d,%d)\"/>", k * 100 / 8, c[0], c[1], c[2]);
        o += stop;
    }
    o += "</linearGradient></defs><rect x=\"10\" y=\"2\" width=\"400\" height=\"16\" fill=\"url(#cw)\"/>"
         "<text x=\"10\" y=\"32\">" + fmt("%+.2f", -kErrorImageRange) + " (too open)</text><text x=\"210\" y=\"32\" text-anchor=\"middle\">0</text>"
         "<text x=\"410\" y=\"32\" text-anchor=\"end\">" + fmt("%+.2f", kErrorImageRange) + " (too dark)</text></svg>\n";
    std::vector<std::string> methods;
    for (const StudyRow& row : r.rows)
        if (std::find(methods.begin(), methods.end(), row.method) == methods.end()) methods.push_back(row.method);
    for (const std::string& m : methods) {
        o += "<h3>" + m + "</h3>\n<div class=\"runs\">\n";
        for (const StudyRow& row : r.rows) {
            if (row.method != m) continue;
            o += "<figure><div class=\"pair\"><img src=\"" + row.ao_png + "\" alt=\"" + m + " AO\"><img src=\"" + row.error_png + "\" alt=\"" +
                 m + " error\"></div><figcaption>" + std::to_string(row.samples) + " samples (" + std::to_string(row.taps) + " taps): " +
                 fmt("%.2f", row.ms) + " ms, RMSE " + fmt("%.4f", row.error.rmse) + ", bias " + fmt("%+.4f", row.error.bias) +
                 (row.pareto ? " &#9733;" : "") + "</figcaption></figure>\n";
        }
        o += "</div>\n";
    }
    o += "</body></html>\n";
    return o;
}

// ---------------------------------------------------------------------------------------------
// Command line.

std::string study_help() {
    return R"(Usage: obscura study [SCENE] [flags]     (SCENE default: builtin:colonnade)

Renders the AO plane with every method and sample count, times the AO pass (median of --runs),
scores it against a ray-traced reference, and writes study.csv, study.json, study.svg,
study.html, reference.png/.exr and runs/<method>-<samples>.{ao.png,error.png,error.exr}.

  --out DIR                 output folder (default out/study)
  --size WxH                image size (default 480x270)
  --camera N                the scene's camera N (default: its first, else one framing the scene)
  --methods LIST            comma-separated (default crytek,hemisphere,hbao,gtao,ssdo,raytraced)
  --samples LIST            sample counts of the screen-space methods, 1..1024 (default 4,8,16,32,64)
  --raytraced-samples LIST  sample counts of the raytraced method (default 1,2,4,8,16,32,64,128,256)
  --reference-samples N     samples of the reference (default 1024; the study's truth should have >= 1024)
  --runs N                  timed runs per row, after one warm-up (default 5)
  --timing median|min       the runs' statistic that the plot and Pareto front use (default median;
                            min is the steadier figure on a loaded machine)
  --ao-radius R             distance limit d (default: the scene's extras, else 0.5)
  --threads N               worker threads (default: all cores)
  --quiet                   no progress on stderr
)";
}

namespace {
std::vector<int> parse_list(const std::string& flag, const std::string& v, int lo, int hi) {
    std::vector<int> out;
    for (const std::string& s : split_list(v)) out.push_back(parse_int(flag, s, lo, hi));
    if (out.empty()) throw StudyUsageError(flag + ": expected a comma-separated list of sample counts");
    return out;
}
}  // namespace

StudyCommand parse_study_command(const std::vector<std::string>& args) {
    StudyCommand c;
    ArgReader r(args);
    while (r.next()) {
        const std::string a = r.name();
        auto next = [&] { return r.value(); };
        if (a == "--help" || a == "-h") {
            c.help = true;
        } else if (a == "--out") {
            c.settings.out = next();
        } else if (a == "--size") {
            parse_size(a, next(), 16384, c.settings.width, c.settings.height);
        } else if (a == "--camera") {
            c.settings.camera = parse_int(a, next(), 0, 1 << 20);
        } else if (a == "--methods") {
            c.settings.methods.clear();
            for (const std::string& m : split_list(next())) {
                AoMethod method;
                try {
                    method = parse_ao_method(m);
                } catch (const Error& e) {
                    throw StudyUsageError(std::string("--methods: ") + e.what());
                }
                if (method == AoMethod::None) throw StudyUsageError("--methods: 'none' is not a method to study");
                c.settings.methods.push_back(method);
            }
            if (c.settings.methods.empty()) throw StudyUsageError("--methods: expected a comma-separated list of methods");
        } else if (a == "--samples") {
            c.settings.samples = parse_list(a, next(), 1, 1024);
        } else if (a == "--raytraced-samples") {
            c.settings.raytraced_samples = parse_list(a, next(), 1, 65536);
        } else if (a == "--reference-samples") {
            c.settings.reference_samples = parse_int(a, next(), 1, 65536);
        } else if (a == "--runs") {
            c.settings.runs = parse_int(a, next(), 1, 1000);
        } else if (a == "--ao-radius") {
            std::string v = next();
            char* end = nullptr;
            float x = std::strtof(v.c_str(), &end);
            if (v.empty() || *end != '\0' || !std::isfinite(x) || x <= 0.f)
                throw StudyUsageError("--ao-radius: expected a positive number, got '" + v + "'");
            c.settings.radius = x;
            c.radius_set = true;
        } else if (a == "--timing") {
            std::string v = next();
            if (v != "median" && v != "min") throw StudyUsageError("--timing: expected median or min, got '" + v + "'");
            c.settings.timing_min = v == "min";
        } else if (a == "--threads") {
            c.threads = parse_int(a, next(), 1, 1024);
        } else if (a == "--quiet" || a == "-q") {
            c.settings.progress = false;
        } else if (a.rfind("-", 0) == 0 && a.size() > 1) {
            throw StudyUsageError("unknown flag '" + a + "' (see obscura study --help)");
        } else if (c.scene.empty()) {
            c.scene = a;
        } else {
            throw StudyUsageError("more than one scene given ('" + c.scene + "' and '" + a + "')");
        }
    }
    if (c.scene.empty()) c.scene = "builtin:colonnade";
    return c;
}
}  // namespace obscura
