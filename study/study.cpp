// obscura study: error against time for every AO method and sample count (see study.h).
#include "study/study.h"

#include <algorithm>
#include <cctype>
#include <optional>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/file_io.h"
#include "core/report_util.h"
#include "core/image_io.h"
#include "core/timer.h"
#include "frame/ao_warnings.h"
#include "frame/frame.h"
#include "frame/scene_effects.h"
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
    if (!safe) throw UsageError("study: custom estimator name '" + name + "' must be letters, digits, '-' or '_'");
    bool builtin = true;
    try {
        parse_ao_method(name);
    } catch (const Error&) {
        builtin = false;
    }
    if (builtin) throw UsageError("study: custom estimator name '" + name + "' is a built-in method's");
    if (!custom[i].estimate) throw UsageError("study: custom estimator '" + name + "' has no function");
    for (size_t j = 0; j < i; ++j)
        if (custom[j].name == name) throw UsageError("study: two custom estimators named '" + name + "'");
}

// A variant's label becomes part of its rows' image names; it needs a function to mean anything.
void check_variant(const StudyVariant& v) {
    const bool safe = !v.name.empty() && std::all_of(v.name.begin(), v.name.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '=' || c == '.' || c == ' ';
    });
    if (!safe) throw UsageError("study: variant name '" + v.name + "' must be letters, digits, '-', '_', '=', '.' or spaces");
    if (!v.apply) throw UsageError("study: variant '" + v.name + "' has no function");
}

// "" for the baseline, else "-" and the label with spaces and '=' made file-name safe:
// "layers=2 thickness=0.05" -> "-layers2_thickness0.05".
std::string variant_stem(const std::string& variant) {
    if (variant.empty()) return "";
    std::string out = "-";
    for (char c : variant) {
        if (c == '=') continue;
        out += c == ' ' ? '_' : c;
    }
    return out;
}

// What a custom estimator returned must be an AO plane of the study's size, finite where scored
// (a caller's mistake, like a bad option: the Python module raises ValueError for it).
void check_custom_estimate(const std::string& name, const Plane<float>& ao, int width, int height, const std::vector<uint8_t>& mask) {
    if (ao.width != width || ao.height != height || ao.data.size() != size_t(width) * size_t(height))
        throw UsageError("study: custom estimator '" + name + "' returned a " + std::to_string(ao.width) + "x" +
                    std::to_string(ao.height) + " plane for a " + std::to_string(width) + "x" + std::to_string(height) + " study");
    for (size_t i = 0; i < ao.data.size(); ++i)
        if (mask[i] && !std::isfinite(ao.data[i]))
            throw UsageError("study: custom estimator '" + name + "' returned a non-finite value at pixel (" +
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
    r.threads = report_threads();
    // The radius as `render` would take it: the option, else the scene's extras, else the default.
    EffectOverrides given;
    given.ao_radius = s.radius;
    const SceneEffects effects = resolve_scene_effects(scene, given);
    const float radius = effects.ao_radius;
    r.radius = radius;
    r.radius_source = effects.ao_radius_source;
    r.bounding_sphere_radius = scene_bounding_sphere_radius(scene);

    FrameSettings base;
    base.width = s.width;
    base.height = s.height;
    base.camera = s.camera;
    base.ao.radius = radius;
    base.ao_radius_source = r.radius_source;

    // The reference.
    FrameSettings rs = base;
    rs.ao.method = AoMethod::Raytraced;
    rs.ao.samples = s.reference_samples;
    rs.buffers = {"AO", "AO.stderr"};
    Frame ref(scene, rs);
    if (s.progress)
        std::fprintf(stderr, "obscura study: %s, %zu triangles, %dx%d, AO radius %g (%s), %d threads; reference: raytraced, %d samples...\n",
                     scene.name.c_str(), scene.triangle_count(), s.width, s.height, double(radius), r.radius_source.c_str(),
                     r.threads, s.reference_samples);
    ref.render();
    const size_t n = size_t(s.width) * size_t(s.height);
    std::vector<uint8_t> mask(n, 0);
    double sum_se = 0.0, sum_se2 = 0.0, max_se = 0.0, sum_ao = 0.0;
    uint64_t covered = 0, signal = 0;
    for (size_t i = 0; i < n; ++i) {
        if (!ref.gb.covered(i)) continue;
        mask[i] = 1;
        ++covered;
        double se = ref.ao_stderr.data[i];
        sum_se += se;
        sum_se2 += se * se;
        max_se = std::max(max_se, se);
        sum_ao += ref.ao.ao.data[i];
        signal += ref.ao.ao.data[i] > 0.05f ? 1 : 0;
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
    r.reference.over_0_05 = double(signal) / double(covered);
    write_ao_png(s.out + "/reference.png", ref.ao.ao, mask);
    write_exr(s.out + "/reference.exr", s.width, s.height,
              {{"AO", ExrType::Float, ref.ao.ao.data.data()}, {"AO.stderr", ExrType::Float, ref.ao_stderr.data.data()}});
    if (s.progress)
        std::fprintf(stderr, "obscura study: reference %.0f ms (BVH build included), mean O %.4f, RMS standard error %.5f over %llu pixels\n",
                     r.reference.ms, r.reference.mean_ao, r.reference.rms_stderr, (unsigned long long)covered);

    // The radius against the pixels, once: every screen-space method sees the reference's view and depth.
    std::string screen_space;
    for (AoMethod m : s.methods)
        if (uses_screen_space_estimate(m)) screen_space += std::string(screen_space.empty() ? "" : ", ") + ao_method_name(m);
    if (!screen_space.empty()) {
        const AoRadiusCoverage c = ao_radius_coverage(ref.gb, ref.view, radius);
        if (c.mostly_under_one_pixel())
            r.warnings.push_back(ao_radius_under_pixel_warning(scene, "study of " + screen_space, radius, r.radius_source, c));
    }
    std::vector<std::pair<AoMethod, std::string>> zero_rows;  // per method, its sample counts whose O is 0 everywhere

    // The sweep: every baseline row (today's rows, in today's order), then every variant's.
    auto applies = [&](const StudyVariant& v, AoMethod m, int samples) {
        return (v.methods.empty() || std::find(v.methods.begin(), v.methods.end(), m) != v.methods.end()) &&
               (v.samples.empty() || std::find(v.samples.begin(), v.samples.end(), samples) != v.samples.end());
    };
    size_t total_rows = s.custom.size();
    for (AoMethod m : s.methods)
        for (int samples : m == AoMethod::Raytraced ? s.raytraced_samples : s.samples) {
            ++total_rows;
            for (const StudyVariant& v : s.variants) total_rows += applies(v, m, samples) ? 1 : 0;
        }
    size_t row_index = 0;
    // A row's timing statistic, error, images and progress line, from its runs and its AO plane.
    auto finish_row = [&](StudyRow& row, const Plane<float>& estimate) {
        row.median_ms = median(row.run_ms);
        row.min_ms = *std::min_element(row.run_ms.begin(), row.run_ms.end());
        row.ms = s.timing_min ? row.min_ms : row.median_ms;
        row.error = ao_error_metrics(estimate, ref.ao.ao, mask);
        const std::string stem = "runs/" + row.method + "-" + std::to_string(row.samples) + variant_stem(row.variant);
        row.ao_png = stem + ".ao.png";
        row.error_png = stem + ".error.png";
        row.error_exr = stem + ".error.exr";
        write_ao_png(s.out + "/" + row.ao_png, estimate, mask);
        write_error_images(s.out + "/" + row.error_png, s.out + "/" + row.error_exr, estimate, ref.ao.ao, mask);
        if (s.progress)
            std::fprintf(stderr, "[%2zu/%zu] %-10s %4d samples (%4d taps)%s%s: %9.2f ms  RMSE %.4f  MAE %.4f  bias %+.4f  >0.1 %5.1f%%\n",
                         row_index, total_rows, row.method.c_str(), row.samples, row.taps, row.variant.empty() ? "" : " ",
                         row.variant.c_str(), row.ms, row.error.rmse, row.error.mae, row.error.bias, 100.0 * row.error.over);
    };
    auto run_row = [&](AoMethod m, int samples, const StudyVariant* variant) {
        ++row_index;
        FrameSettings fs = base;
        fs.ao.method = m;
        fs.ao.samples = samples;
        if (variant) variant->apply(fs);
        fs.buffers = {"AO"};
        Frame f(scene, fs);
        // The pass of the method the row ends with (a variant may name another, e.g. a hybrid).
        const std::string pass = std::string("ao.") + ao_method_name(fs.ao.method);
        StudyRow row;
        row.method = ao_method_name(fs.ao.method);
        row.samples = fs.ao.samples;
        if (variant) {
            row.variant = variant->name;
            row.axis = variant->axis;
        }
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
            // Every ao.* pass of the frame: one for most methods, hybrid's four (frame/passes_ao.cpp).
            double ms = 0.0;
            for (const PassStats& q : f.graph.stats())
                if (q.name.rfind("ao.", 0) == 0) ms += q.ms;
            row.run_ms.push_back(ms);
        }
        if (!variant && uses_screen_space_estimate(m) && ao_is_zero_where_covered(f.ao.ao, f.gb)) {
            if (zero_rows.empty() || zero_rows.back().first != m) zero_rows.push_back({m, ""});
            zero_rows.back().second += (zero_rows.back().second.empty() ? "" : ", ") + std::to_string(samples);
        }
        if (f.is_live("AO.rays")) {
            // Where the rays went: samples per pixel of the adaptive or hybrid pass, as an image.
            double sum = 0.0, most = 0.0;
            uint64_t covered = 0;
            for (size_t i = 0; i < f.ao_rays.data.size(); ++i)
                if (f.gb.covered(i)) {
                    sum += double(f.ao_rays.data[i]);
                    most = std::max(most, double(f.ao_rays.data[i]));
                    ++covered;
                }
            row.mean_rays = covered > 0 ? sum / double(covered) : 0.0;
            // An adaptive pass reports its cap as samples_per_pixel; the rays it traced are what it cost.
            if (fs.ao.method == AoMethod::Raytraced) row.taps = int(std::lround(row.mean_rays));
            row.max_rays = most;
            Plane<float> scaled(f.ao_rays.width, f.ao_rays.height, 0.0f);
            for (size_t i = 0; i < scaled.data.size(); ++i)
                scaled.data[i] = most > 0.0 ? float(double(f.ao_rays.data[i]) / most) : 0.0f;
            row.rays_png = "runs/" + row.method + "-" + std::to_string(row.samples) + variant_stem(row.variant) + ".rays.png";
            write_ao_png(s.out + "/" + row.rays_png, scaled, mask);
        }
        finish_row(row, f.ao.ao);
        r.rows.push_back(std::move(row));
    };
    for (AoMethod m : s.methods)
        if (m == AoMethod::None) throw Error("study: 'none' is not a method to study");
    for (size_t i = 0; i < s.variants.size(); ++i) {
        check_variant(s.variants[i]);
        for (size_t j = 0; j < i; ++j)
            if (variant_stem(s.variants[j].name) == variant_stem(s.variants[i].name))
                throw UsageError("study: two variants named '" + s.variants[i].name + "'");
    }
    for (AoMethod m : s.methods)
        for (int samples : m == AoMethod::Raytraced ? s.raytraced_samples : s.samples) run_row(m, samples, nullptr);
    for (const StudyVariant& v : s.variants)
        for (AoMethod m : s.methods)
            for (int samples : m == AoMethod::Raytraced ? s.raytraced_samples : s.samples)
                if (applies(v, m, samples)) run_row(m, samples, &v);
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

    for (const auto& [m, counts] : zero_rows)
        r.warnings.push_back(ao_zero_warning(scene, std::string("study of ") + ao_method_name(m) + " at " + counts + " samples",
                                             radius, r.radius_source, covered));

    if (s.compact) {
        std::vector<AoMethod> methods;
        for (AoMethod m : s.methods)
            if (uses_screen_space_estimate(m)) methods.push_back(m);  // raytraced, the reference's own method: no G-buffer error to see
        r.compact = study_compact_rows(scene, base, methods, s.compact_samples, s.runs);
        write_text_file(s.out + "/compact.md", study_compact_markdown(r.compact));
        if (s.progress) std::fprintf(stderr, "obscura study: compact G-buffer against full float:\n%s", study_compact_markdown(r.compact).c_str());
    }
    std::string svg = study_svg(r);
    write_text_file(s.out + "/study.csv", study_csv(r));
    write_text_file(s.out + "/study.json", study_json(r));
    write_text_file(s.out + "/study.svg", svg);
    write_text_file(s.out + "/study.html", study_html(r, svg));
    if (s.progress) std::fprintf(stderr, "obscura study: AO radius %g (%s)\n", double(radius), r.radius_source.c_str());
    if (s.progress)
        std::fprintf(stderr, "obscura study: wrote %s/study.csv, study.json, study.svg, study.html, reference.{png,exr}, runs/ (%.1f s)\n",
                     s.out.c_str(), total.ms() / 1000.0);
    // Even without progress: the study ran, but what it measured may be AO that does nothing.
    for (const std::string& w : r.warnings) std::fprintf(stderr, "obscura: warning: %s\n", w.c_str());
    return r;
}

}  // namespace obscura
