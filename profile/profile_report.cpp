// The profile's report writers: profile.csv, profile.json, profile.svg and profile.html (profile.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/report_util.h"
#include "profile/profile.h"

namespace obscura {
namespace {
const char* const kColours[3] = {"#d62728", "#ff7f0e", "#1f77b4"};  // one per kProfilePipelines entry
}  // namespace

std::string profile_csv(const ProfileResult& r) {
    // profile.csv
    const ProfileSettings& s = r.settings;
    std::ostringstream csv;
    csv << "scene,width,height,threads,layers,lights,pipeline,light_culling,runs,metric,median_ms,min_ms,max_ms,wall_median_ms,cpu_median_ms,fragments,"
           "covered_pixels,depth_complexity,fragments_shaded,light_evaluations,bytes_read,bytes_written,gbuffer_bytes\n";
    for (const ProfileRow& row : r.rows) {
        char b[512];
        std::snprintf(b, sizeof b, "%s,%d,%d,%d,%d,%d,%s,%s,%d,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%llu,%llu,%.3f,%llu,%llu,%llu,%llu,%llu\n", s.scene.c_str(), s.width,
                      s.height, r.threads, row.layers, row.lights, row.pipeline.c_str(), row.culling.c_str(), s.runs, s.cpu_metric ? "cpu" : "wall",
                      row.median_ms, row.min_ms, row.max_ms, row.wall_median_ms, row.cpu_median_ms,
                      (unsigned long long)row.fragments, (unsigned long long)row.covered, row.depth_complexity(),
                      (unsigned long long)row.fragments_shaded, (unsigned long long)row.light_evaluations, (unsigned long long)row.bytes_read,
                      (unsigned long long)row.bytes_written, (unsigned long long)row.gbuffer_bytes);
        csv << b;
    }
    return csv.str();

}

std::string profile_json(const ProfileResult& r) {
    // profile.json
    const ProfileSettings& s = r.settings;
    nlohmann::json j;
    j["scene"] = s.scene;
    j["width"] = s.width;
    j["height"] = s.height;
    j["threads"] = r.threads;
    j["runs"] = s.runs;
    j["order"] = s.back_to_front ? "back-to-front" : "scene";
    j["metric"] = s.cpu_metric ? "cpu" : "wall";
    j["lights"] = s.lights;
    j["layers"] = s.layers;
    j["configurations"] = nlohmann::json::array();
    for (const ProfileRow& row : r.rows) {
        nlohmann::json rj = {{"layers", row.layers}, {"lights", row.lights}, {"pipeline", row.pipeline}, {"light_culling", row.culling},
                             {"median_ms", row.median_ms}, {"min_ms", row.min_ms}, {"max_ms", row.max_ms}, {"wall_median_ms", row.wall_median_ms},
                             {"cpu_median_ms", row.cpu_median_ms}, {"fragments", row.fragments},
                             {"covered_pixels", row.covered}, {"fragments_shaded", row.fragments_shaded},
                             {"light_evaluations", row.light_evaluations}, {"bytes_read", row.bytes_read},
                             {"bytes_written", row.bytes_written}, {"gbuffer_bytes", row.gbuffer_bytes}};
        rj["pass_median_ms"] = row.pass_ms;
        j["configurations"].push_back(rj);
    }
    j["crossovers"] = nlohmann::json::array();
    for (const Crossover& c : r.crossovers)
        j["crossovers"].push_back({{"layers", c.layers}, {"light_culling", c.culling}, {"a", c.a}, {"b", c.b}, {"lights", c.lights}, {"ms", c.ms}});
    return j.dump(2) + "\n";

}

// One panel per (layers, culling): frame time (log) against light count (log), a curve per pipeline.
std::string profile_svg(const ProfileResult& result) {
    const std::vector<ProfileRow>& rows = result.rows;
    const std::vector<int>&layers = result.settings.layers, &lights = result.settings.lights;
    const std::vector<Crossover>& cross = result.crossovers;
    const std::string& scene = result.settings.scene;
    const int w = result.settings.width, h = result.settings.height, threads = result.threads;
    const bool cpu_metric = result.settings.cpu_metric;
    const int pw = 300, ph = 220, ml = 56, mt = 46, gap = 64;
    const int cols = 3, nrows = int(layers.size());
    const int W = ml + cols * (pw + gap) + 150, H = mt + nrows * (ph + gap + 20) + 30;
    double tmin = 1e300, tmax = 0;
    for (const ProfileRow& r : rows) {
        tmin = std::min(tmin, r.median_ms);
        tmax = std::max(tmax, r.median_ms);
    }
    double lt0 = std::floor(std::log10(std::max(tmin, 1e-3))), lt1 = std::ceil(std::log10(std::max(tmax, 1e-3)));
    if (lt1 <= lt0) lt1 = lt0 + 1;
    double lx0 = std::log10(double(lights.front())), lx1 = std::log10(double(lights.back()));
    if (lx1 <= lx0) lx1 = lx0 + 1;
    std::ostringstream s;
    char b[512];
    std::snprintf(b, sizeof b, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" viewBox=\"0 0 %d %d\" font-family=\"sans-serif\" font-size=\"11\">\n", W, H, W, H);
    s << b << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    std::snprintf(b, sizeof b, "<text x=\"%d\" y=\"18\" font-size=\"14\" font-weight=\"bold\">%s, %dx%d, %d thread(s): %s (median ms) against light count</text>\n",
                  ml, html_escape(scene).c_str(), w, h, threads, cpu_metric ? "frame CPU time" : "frame time");
    s << b;
    s << "<text x=\"" << ml << "\" y=\"34\" fill=\"#555\">log-log; one curve per pipeline; circles mark where two pipelines' times cross</text>\n";
    for (int ri = 0; ri < nrows; ++ri)
        for (int ci = 0; ci < cols; ++ci) {
            const int x0 = ml + ci * (pw + gap), y0 = mt + 14 + ri * (ph + gap + 20);
            auto X = [&](double n) { return x0 + (std::log10(n) - lx0) / (lx1 - lx0) * pw; };
            auto Y = [&](double ms) { return y0 + ph - (std::log10(std::max(ms, 1e-3)) - lt0) / (lt1 - lt0) * ph; };
            double complexity = 0.0;  // fragments per covered pixel of one geometry pass (deferred's)
            for (const ProfileRow& r : rows)
                if (r.layers == layers[size_t(ri)] && r.pipeline == std::string("deferred") && r.covered) complexity = double(r.fragments) / double(r.covered);
            std::snprintf(b, sizeof b, "<text x=\"%d\" y=\"%d\" font-weight=\"bold\">layers=%d (depth complexity %.2f), light culling %s</text>\n", x0, y0 - 6,
                          layers[size_t(ri)], complexity, kProfileCulling[ci]);
            s << b;
            std::snprintf(b, sizeof b, "<rect x=\"%d\" y=\"%d\" width=\"%d\" height=\"%d\" fill=\"none\" stroke=\"#888\"/>\n", x0, y0, pw, ph);
            s << b;
            for (double e = lt0; e <= lt1 + 1e-9; e += 1) {
                double y = Y(std::pow(10.0, e));
                std::snprintf(b, sizeof b, "<line x1=\"%d\" y1=\"%.1f\" x2=\"%d\" y2=\"%.1f\" stroke=\"#eee\"/><text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%g ms</text>\n",
                              x0, y, x0 + pw, y, x0 - 3, y + 4, std::pow(10.0, e));
                s << b;
            }
            for (int n : lights) {
                double x = X(n);
                std::snprintf(b, sizeof b, "<line x1=\"%.1f\" y1=\"%d\" x2=\"%.1f\" y2=\"%d\" stroke=\"#eee\"/><text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%d</text>\n",
                              x, y0, x, y0 + ph, x, y0 + ph + 13, n);
                s << b;
            }
            std::snprintf(b, sizeof b, "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\" fill=\"#555\">lights</text>\n", x0 + pw / 2.0, y0 + ph + 26);
            s << b;
            for (int p = 0; p < 3; ++p) {
                std::string pts;
                for (int n : lights)
                    for (const ProfileRow& r : rows)
                        if (r.layers == layers[size_t(ri)] && r.culling == kProfileCulling[ci] && r.pipeline == kProfilePipelines[p] && r.lights == n) {
                            std::snprintf(b, sizeof b, "%.1f,%.1f ", X(n), Y(r.median_ms));
                            pts += b;
                        }
                s << "<polyline fill=\"none\" stroke-width=\"2\" stroke=\"" << kColours[p] << "\" points=\"" << pts << "\"/>\n";
            }
            for (const Crossover& c : cross)
                if (c.layers == layers[size_t(ri)] && c.culling == kProfileCulling[ci]) {
                    std::snprintf(b, sizeof b, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"5\" fill=\"none\" stroke=\"black\" stroke-width=\"1.5\"><title>%s = %s at ~%.0f lights (%.2f ms)</title></circle>\n",
                                  X(c.lights), Y(c.ms), c.a.c_str(), c.b.c_str(), c.lights, c.ms);
                    s << b;
                    std::snprintf(b, sizeof b, "<text x=\"%.1f\" y=\"%.1f\" font-size=\"9\">%.0f</text>\n", X(c.lights) + 6, Y(c.ms) - 6, c.lights);
                    s << b;
                }
        }
    const int lx = ml + cols * (pw + gap) + 4;
    for (int p = 0; p < 3; ++p) {
        std::snprintf(b, sizeof b, "<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" stroke=\"%s\" stroke-width=\"3\"/><text x=\"%d\" y=\"%d\">%s</text>\n",
                      lx, mt + 30 + 18 * p, lx + 20, mt + 30 + 18 * p, kColours[p], lx + 26, mt + 34 + 18 * p, kProfilePipelines[p]);
        s << b;
    }
    std::snprintf(b, sizeof b, "<circle cx=\"%d\" cy=\"%d\" r=\"5\" fill=\"none\" stroke=\"black\"/><text x=\"%d\" y=\"%d\">crossover (lights)</text>\n",
                  lx + 10, mt + 30 + 18 * 3, lx + 26, mt + 34 + 18 * 3);
    s << b << "</svg>\n";
    return s.str();
}

std::string profile_html(const ProfileResult& r, const std::string& svg) {
    const ProfileSettings& s = r.settings;
    std::ostringstream html;
    html << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>obscura profile: " << html_escape(s.scene)
         << "</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1400px}table{border-collapse:collapse;font-size:12px}"
            "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f4f4f4}td.l{text-align:left}</style></head><body>\n";
    html << "<h1>Forward vs deferred: " << html_escape(s.scene) << "</h1>\n<p>" << s.width << "x" << s.height << ", " << r.threads
         << " thread(s), " << (s.cpu_metric ? "process CPU time per frame" : "wall-clock time per frame") << ", median of " << s.runs
         << " interleaved renders after one warm-up per configuration; triangles submitted "
         << (s.back_to_front ? "back to front (farthest first: forward shading's worst case)" : "in the scene's order")
         << (r.layered ? "; builtin:spheres seen from a low camera down its rows, so layers overlap on screen" : "") << ". Lights are added with "
            "<code>--lights N</code> (point lights with a finite range placed in the scene bounds), on top of the scene's own.</p>\n";
    html << svg;
    html << "<h2>Crossovers</h2>\n<ul>\n";
    for (const Crossover& c : r.crossovers) {
        char b[256];
        std::snprintf(b, sizeof b, "<li>layers=%d, culling %s: %s and %s cross at ~%.0f lights (%.2f ms)</li>\n", c.layers, c.culling.c_str(),
                      c.a.c_str(), c.b.c_str(), c.lights, c.ms);
        html << b;
    }
    if (r.crossovers.empty()) html << "<li>none in this sweep: one pipeline is faster at every light count</li>\n";
    html << "</ul>\n<h2>Counters</h2>\n<p>Fragments: rasterized over all geometry passes (forward-zprepass rasterizes twice). "
            "Depth complexity: fragments per covered pixel in one pass. Shaded: fragments given to shade_blinn_phong. "
            "Light evaluations: lights looped over in shading (after culling). Bytes: per-pixel buffer traffic modelled from the counts.</p>\n"
            "<table><tr><th>layers</th><th>lights</th><th>culling</th><th>pipeline</th><th>median ms</th><th>min</th><th>max</th><th>wall median</th><th>CPU median</th>"
            "<th>fragments</th><th>depth complexity</th><th>shaded</th><th>light evaluations</th><th>bytes read</th><th>bytes written</th>"
            "<th>G-buffer bytes</th><th>passes (median ms)</th></tr>\n";
    for (const ProfileRow& row : r.rows) {
        char b[1024];
        std::string passes;
        for (const auto& [k, v] : row.pass_ms) {
            char pb[96];
            std::snprintf(pb, sizeof pb, "%s %.2f; ", k.c_str(), v);
            passes += pb;
        }
        std::snprintf(b, sizeof b, "<tr><td>%d</td><td>%d</td><td class=l>%s</td><td class=l>%s</td><td>%.2f</td><td>%.2f</td><td>%.2f</td><td>%.2f</td><td>%.2f</td>"
                      "<td>%llu</td><td>%.2f</td><td>%llu</td><td>%llu</td><td>%llu</td><td>%llu</td><td>%llu</td><td class=l>%s</td></tr>\n",
                      row.layers, row.lights, row.culling.c_str(), row.pipeline.c_str(), row.median_ms, row.min_ms, row.max_ms, row.wall_median_ms,
                      row.cpu_median_ms, (unsigned long long)row.fragments, row.depth_complexity(), (unsigned long long)row.fragments_shaded,
                      (unsigned long long)row.light_evaluations, (unsigned long long)row.bytes_read, (unsigned long long)row.bytes_written,
                      (unsigned long long)row.gbuffer_bytes, html_escape(passes).c_str());
        html << b;
    }
    html << "</table>\n</body></html>\n";
    return html.str();
}
}  // namespace obscura
