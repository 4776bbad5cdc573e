// obscura profile SCENE: sweeps the number of lights and the depth complexity over the three
// pipelines and the three light-culling modes, times each configuration (median of several
// renders after one warm-up), and writes profile.csv, profile.json, profile.svg (frame time
// against light count, one curve per pipeline, crossovers marked) and profile.html (the plot and
// the counters that explain it; no network).
#include "profile.h"

#include <tbb/global_control.h>
#include <tbb/info.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"
#include "core/file_io.h"
#include "core/timer.h"
#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura {
namespace {
const char* kHelp = R"(Usage: obscura profile SCENE [flags]

Renders SCENE with every pipeline (forward, forward-zprepass, deferred) and light-culling mode
(none, tiled, clustered) for each light count and depth complexity, and writes DIR/profile.csv,
profile.json, profile.svg and profile.html. Depth complexity is builtin:spheres' layers=
parameter (grids stacked in depth), seen from a low camera looking along the rows so that the
layers overlap on screen; for other scenes only the scene as it is, from its own camera.

  --out DIR          output folder (default out/profile)
  --size WxH         image size (default 480x270)
  --lights LIST      light counts added with --lights (default 1,4,16,64,256,1024)
  --layers LIST      depth complexities for builtin:spheres (default 1,4)
  --runs N           timed renders per configuration, median reported (default 5; one warm-up
                     before; the nine pipeline x culling configurations of a light count interleaved)
  --order ORDER      triangle submission order: back-to-front (default; the farthest layer first,
                     forward shading's worst case, which a depth pre-pass or deferred avoids)
                     or scene (the scene's own order: builtin:spheres submits front to back)
  --metric M         what is plotted and compared: wall (default; frame time) or cpu (process CPU
                     time of the render, all threads: on a machine shared with other work it
                     measures the work rather than the share of the cores the run was given;
                     use it with --threads 1, where no worker spins)
  --threads N        worker threads (default all cores)
  --quiet            no progress on stderr
  --allow-external-uris  let the scene's URIs name files outside its folder
)";

std::vector<int> parse_list(const std::string& flag, const std::string& v, int lo, int hi) {
    std::vector<int> out;
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ',')) {
        char* end = nullptr;
        long x = std::strtol(item.c_str(), &end, 10);
        if (item.empty() || *end || x < lo || x > hi)
            throw ProfileUsageError(flag + ": expected comma-separated whole numbers from " + std::to_string(lo) + " to " +
                                    std::to_string(hi) + ", got '" + v + "'");
        out.push_back(int(x));
    }
    if (out.empty()) throw ProfileUsageError(flag + " needs at least one value");
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

// builtin:spheres with layers=L (replacing any layers= in the spec).
std::string with_layers(const std::string& spec, int layers) {
    std::string base = spec, query;
    size_t q = spec.find('?');
    if (q != std::string::npos) {
        base = spec.substr(0, q);
        std::stringstream ss(spec.substr(q + 1));
        std::string kv;
        while (std::getline(ss, kv, '&'))
            if (kv.rfind("layers=", 0) != 0 && !kv.empty()) query += (query.empty() ? "" : "&") + kv;
    }
    query += (query.empty() ? "" : "&") + std::string("layers=") + std::to_string(layers);
    return base + "?" + query;
}

// A low camera looking down the rows of builtin:spheres, so that layers stack up on screen.
void add_depth_camera(Scene& scene) {
    dvec3 lo(1e300), hi(-1e300);
    for (const dvec3& p : scene.positions)
        if (p.y > 1e-3) {  // the spheres, not the floor (y = 0)
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
    if (!(lo.x <= hi.x)) return;
    const double width = hi.x - lo.x;
    const dvec3 eye(0.5 * (lo.x + hi.x), 1.6, hi.z + 0.9 * width);
    const dvec3 target(0.5 * (lo.x + hi.x), 0.4, std::max(lo.z, hi.z - 4.0 * width));
    Camera c;
    c.position = eye;
    c.forward = vec3(glm::normalize(target - eye));
    c.right = glm::normalize(glm::cross(c.forward, vec3(0, 1, 0)));
    c.up = glm::cross(c.right, c.forward);
    c.yfov = 0.7f;
    c.znear = 0.05f;
    scene.cameras.insert(scene.cameras.begin(), c);
}

struct Row {
    int layers = 1, lights = 0;
    std::string pipeline, culling;
    double median_ms = 0, min_ms = 0, max_ms = 0;  // the plotted metric (wall or cpu)
    double wall_median_ms = 0, cpu_median_ms = 0;
    std::map<std::string, double> pass_ms;  // median of each pass
    uint64_t fragments = 0, fragments_shaded = 0, light_evaluations = 0, bytes_read = 0, bytes_written = 0;
    uint64_t covered = 0, gbuffer_bytes = 0;
};

double process_cpu_ms() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) * 1e3 + double(t.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

const char* kPipelines[] = {"forward", "forward-zprepass", "deferred"};
const char* kCulling[] = {"none", "tiled", "clustered"};
const char* kColours[] = {"#d62728", "#ff7f0e", "#1f77b4"};

std::string esc(const std::string& s) {
    std::string o;
    for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
    return o;
}

struct Crossover { int layers; std::string culling, a, b; double lights, ms; };

// Where two pipelines' curves cross between consecutive light counts (log-log interpolation).
std::vector<Crossover> crossovers(const std::vector<Row>& rows, const std::vector<int>& layers, const std::vector<int>& lights) {
    std::vector<Crossover> out;
    auto find = [&](int ly, const std::string& c, const std::string& p, int n) -> const Row* {
        for (const Row& r : rows)
            if (r.layers == ly && r.culling == c && r.pipeline == p && r.lights == n) return &r;
        return nullptr;
    };
    for (int ly : layers)
        for (const char* c : kCulling)
            for (int a = 0; a < 3; ++a)
                for (int b = a + 1; b < 3; ++b)
                    for (size_t k = 0; k + 1 < lights.size(); ++k) {
                        const Row *a0 = find(ly, c, kPipelines[a], lights[k]), *a1 = find(ly, c, kPipelines[a], lights[k + 1]);
                        const Row *b0 = find(ly, c, kPipelines[b], lights[k]), *b1 = find(ly, c, kPipelines[b], lights[k + 1]);
                        if (!a0 || !a1 || !b0 || !b1) continue;
                        double d0 = std::log(a0->median_ms) - std::log(b0->median_ms);
                        double d1 = std::log(a1->median_ms) - std::log(b1->median_ms);
                        if (!(d0 * d1 < 0.0)) continue;
                        double t = d0 / (d0 - d1);
                        double lx = std::log(double(lights[k])) + t * (std::log(double(lights[k + 1])) - std::log(double(lights[k])));
                        double ly_ms = std::log(a0->median_ms) + t * (std::log(a1->median_ms) - std::log(a0->median_ms));
                        out.push_back({ly, c, kPipelines[a], kPipelines[b], std::exp(lx), std::exp(ly_ms)});
                    }
    return out;
}

// One panel per (layers, culling): frame time (log) against light count (log), a curve per pipeline.
std::string make_svg(const std::string& scene, const std::vector<Row>& rows, const std::vector<int>& layers,
                     const std::vector<int>& lights, const std::vector<Crossover>& cross, int w, int h, int threads, bool cpu_metric) {
    const int pw = 300, ph = 220, ml = 56, mt = 46, gap = 64;
    const int cols = 3, nrows = int(layers.size());
    const int W = ml + cols * (pw + gap) + 150, H = mt + nrows * (ph + gap + 20) + 30;
    double tmin = 1e300, tmax = 0;
    for (const Row& r : rows) {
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
                  ml, esc(scene).c_str(), w, h, threads, cpu_metric ? "frame CPU time" : "frame time");
    s << b;
    s << "<text x=\"" << ml << "\" y=\"34\" fill=\"#555\">log-log; one curve per pipeline; circles mark where two pipelines' times cross</text>\n";
    for (int ri = 0; ri < nrows; ++ri)
        for (int ci = 0; ci < cols; ++ci) {
            const int x0 = ml + ci * (pw + gap), y0 = mt + 14 + ri * (ph + gap + 20);
            auto X = [&](double n) { return x0 + (std::log10(n) - lx0) / (lx1 - lx0) * pw; };
            auto Y = [&](double ms) { return y0 + ph - (std::log10(std::max(ms, 1e-3)) - lt0) / (lt1 - lt0) * ph; };
            double complexity = 0.0;  // fragments per covered pixel of one geometry pass (deferred's)
            for (const Row& r : rows)
                if (r.layers == layers[size_t(ri)] && r.pipeline == std::string("deferred") && r.covered) complexity = double(r.fragments) / double(r.covered);
            std::snprintf(b, sizeof b, "<text x=\"%d\" y=\"%d\" font-weight=\"bold\">layers=%d (depth complexity %.2f), light culling %s</text>\n", x0, y0 - 6,
                          layers[size_t(ri)], complexity, kCulling[ci]);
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
                    for (const Row& r : rows)
                        if (r.layers == layers[size_t(ri)] && r.culling == kCulling[ci] && r.pipeline == kPipelines[p] && r.lights == n) {
                            std::snprintf(b, sizeof b, "%.1f,%.1f ", X(n), Y(r.median_ms));
                            pts += b;
                        }
                s << "<polyline fill=\"none\" stroke-width=\"2\" stroke=\"" << kColours[p] << "\" points=\"" << pts << "\"/>\n";
            }
            for (const Crossover& c : cross)
                if (c.layers == layers[size_t(ri)] && c.culling == kCulling[ci]) {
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
                      lx, mt + 30 + 18 * p, lx + 20, mt + 30 + 18 * p, kColours[p], lx + 26, mt + 34 + 18 * p, kPipelines[p]);
        s << b;
    }
    std::snprintf(b, sizeof b, "<circle cx=\"%d\" cy=\"%d\" r=\"5\" fill=\"none\" stroke=\"black\"/><text x=\"%d\" y=\"%d\">crossover (lights)</text>\n",
                  lx + 10, mt + 30 + 18 * 3, lx + 26, mt + 34 + 18 * 3);
    s << b << "</svg>\n";
    return s.str();
}
}  // namespace

int run_profile_command(const std::vector<std::string>& args) {
    std::string scene_spec, out = "out/profile";
    int width = 480, height = 270, runs = 5, threads = 0;
    std::vector<int> lights = {1, 4, 16, 64, 256, 1024}, layers = {1, 4};
    bool quiet = false, layers_set = false, back_to_front = true, cpu_metric = false;
    ArgReader r(args);
    while (r.next()) {
        const std::string a = r.name();
        auto next = [&] { return r.value(); };
        auto number = [&](const std::string& v, int lo, int hi) { return parse_int(a, v, lo, hi); };
        if (a == "--help" || a == "-h") {
            std::printf("%s", kHelp);
            return 0;
        } else if (a == "--out") {
            out = next();
        } else if (a == "--size") {
            parse_size(a, next(), 8192, width, height);
        } else if (a == "--lights") {
            lights = parse_list(a, next(), 0, 65536);
        } else if (a == "--layers") {
            layers = parse_list(a, next(), 1, 64);
            layers_set = true;
        } else if (a == "--runs") {
            runs = number(next(), 1, 101);
        } else if (a == "--threads") {
            threads = number(next(), 1, 1024);
        } else if (a == "--order") {
            std::string v = next();
            if (v != "back-to-front" && v != "scene") throw ProfileUsageError("--order: expected back-to-front or scene, got '" + v + "'");
            back_to_front = v == "back-to-front";
        } else if (a == "--metric") {
            std::string v = next();
            if (v != "wall" && v != "cpu") throw ProfileUsageError("--metric: expected wall or cpu, got '" + v + "'");
            cpu_metric = v == "cpu";
        } else if (a == "--quiet" || a == "-q") {
            quiet = true;
        } else if (r.is_flag()) {
            throw ProfileUsageError("unknown flag '" + a + "' (see obscura profile --help)");
        } else if (scene_spec.empty()) {
            scene_spec = a;
        } else {
            throw ProfileUsageError("more than one scene given ('" + scene_spec + "' and '" + a + "')");
        }
    }
    if (scene_spec.empty()) throw ProfileUsageError("profile needs a SCENE (a .gltf/.glb/.obj file or builtin:NAME)");
    const bool layered = scene_spec.rfind("builtin:spheres", 0) == 0;
    if (!layered) {
        if (layers_set) throw ProfileUsageError("--layers: only builtin:spheres has a depth-complexity parameter (layers=)");
        layers = {1};
    }
    threads = threads > 0 ? threads : tbb::info::default_concurrency();
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    ensure_output_dir(out);

    std::vector<Row> rows;
    const size_t total = layers.size() * lights.size() * 9;
    size_t done = 0;
    Stopwatch wall;
    for (int ly : layers) {
        const std::string spec = layered ? with_layers(scene_spec, ly) : scene_spec;
        Scene scene = load_scene(spec);
        if (layered) add_depth_camera(scene);
        if (back_to_front) {
            // Farthest first: sort triangles by the view depth of their centroid, descending.
            FrameSettings probe;
            probe.width = width;
            probe.height = height;
            Frame f(scene, probe);
            const size_t nt = scene.triangle_count();
            std::vector<std::pair<float, uint32_t>> key(nt);
            for (size_t t = 0; t < nt; ++t) {
                const uint32_t* v = &scene.indices[3 * t];
                vec3 c = (f.view.relative(scene.positions[v[0]]) + f.view.relative(scene.positions[v[1]]) + f.view.relative(scene.positions[v[2]])) / 3.0f;
                key[t] = {glm::dot(c, f.view.forward), uint32_t(t)};
            }
            std::stable_sort(key.begin(), key.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
            Scene sorted = scene;
            for (size_t t = 0; t < nt; ++t) {
                // key ascending: nearest first; fill from the back so the farthest is submitted first
                const uint32_t src = key[nt - 1 - t].second;
                for (int k = 0; k < 3; ++k) sorted.indices[3 * t + size_t(k)] = scene.indices[3 * size_t(src) + size_t(k)];
                sorted.triangle_material[t] = scene.triangle_material[src];
                sorted.triangle_object[t] = scene.triangle_object[src];
            }
            scene = std::move(sorted);
        }
        for (int n : lights) {
            // The nine configurations at this light count are timed interleaved, round by round
            // (each round starting one later), so a burst of load on a shared machine falls on
            // all of them rather than on one; the median of the rounds is reported.
            struct Config { const char* culling; const char* pipeline; std::unique_ptr<Frame> frame;
                            std::vector<double> ms, cpu; std::map<std::string, std::vector<double>> pass_ms; };
            std::vector<Config> configs;
            for (const char* c : kCulling)
                for (const char* p : kPipelines) {
                    FrameSettings fs;
                    fs.width = width;
                    fs.height = height;
                    fs.pipeline = parse_pipeline(p);
                    fs.light_culling = parse_light_culling(c);
                    fs.extra_lights = n;
                    fs.ao.method = AoMethod::None;
                    configs.push_back({c, p, std::make_unique<Frame>(scene, fs), {}, {}, {}});
                    configs.back().frame->render();  // warm-up
                }
            for (int r = 0; r < runs; ++r)
                for (size_t k = 0; k < configs.size(); ++k) {
                    Config& cf = configs[(k + size_t(r)) % configs.size()];
                    const double cpu0 = process_cpu_ms();
                    Stopwatch sw;
                    cf.frame->render();
                    cf.ms.push_back(sw.ms());
                    cf.cpu.push_back(process_cpu_ms() - cpu0);
                    for (const PassStats& ps : cf.frame->graph.stats()) cf.pass_ms[ps.name].push_back(ps.ms);
                }
            for (Config& cf : configs) {
                Frame& frame = *cf.frame;
                Row row;
                row.layers = ly;
                row.lights = n;
                row.pipeline = cf.pipeline;
                row.culling = cf.culling;
                const std::vector<double>& m = cpu_metric ? cf.cpu : cf.ms;
                row.wall_median_ms = median(cf.ms);
                row.cpu_median_ms = median(cf.cpu);
                row.median_ms = median(m);
                row.min_ms = *std::min_element(m.begin(), m.end());
                row.max_ms = *std::max_element(m.begin(), m.end());
                for (auto& [k, v] : cf.pass_ms) row.pass_ms[k] = median(v);
                for (const PassStats& ps : frame.graph.stats()) {
                    auto get = [&](const char* k) {
                        auto it = ps.counters.find(k);
                        return it == ps.counters.end() ? uint64_t(0) : it->second.integer;
                    };
                    row.fragments += get("fragments");
                    row.fragments_shaded += get("fragments_shaded");
                    row.light_evaluations += get("light_evaluations");
                    row.bytes_read += get("bytes_read");
                    row.bytes_written += get("bytes_written");
                }
                for (uint32_t t : frame.vis.triangle.data) row.covered += t != kNoTriangle;
                row.gbuffer_bytes = frame.gbuffer_bytes();
                rows.push_back(row);
                ++done;
                if (!quiet)
                    std::fprintf(stderr, "[%3zu/%zu] layers=%d lights=%-5d %-9s %-16s %9.2f ms   (%.0f s elapsed)\n", done, total, ly, n,
                                 cf.culling, cf.pipeline, row.median_ms, wall.ms() / 1000.0);
            }
        }
    }
    std::vector<Crossover> cross = crossovers(rows, layers, lights);

    // profile.csv
    std::ostringstream csv;
    csv << "scene,width,height,threads,layers,lights,pipeline,light_culling,runs,metric,median_ms,min_ms,max_ms,wall_median_ms,cpu_median_ms,fragments,"
           "covered_pixels,depth_complexity,fragments_shaded,light_evaluations,bytes_read,bytes_written,gbuffer_bytes\n";
    for (const Row& r : rows) {
        char b[512];
        std::snprintf(b, sizeof b, "%s,%d,%d,%d,%d,%d,%s,%s,%d,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%llu,%llu,%.3f,%llu,%llu,%llu,%llu,%llu\n", scene_spec.c_str(), width,
                      height, threads, r.layers, r.lights, r.pipeline.c_str(), r.culling.c_str(), runs, cpu_metric ? "cpu" : "wall",
                      r.median_ms, r.min_ms, r.max_ms, r.wall_median_ms, r.cpu_median_ms,
                      (unsigned long long)r.fragments, (unsigned long long)r.covered,
                      r.covered ? double(r.pipeline == "forward-zprepass" ? r.fragments / 2 : r.fragments) / double(r.covered) : 0.0,
                      (unsigned long long)r.fragments_shaded, (unsigned long long)r.light_evaluations, (unsigned long long)r.bytes_read,
                      (unsigned long long)r.bytes_written, (unsigned long long)r.gbuffer_bytes);
        csv << b;
    }
    write_text_file(out + "/profile.csv", csv.str());

    // profile.json
    nlohmann::json j;
    j["scene"] = scene_spec;
    j["width"] = width;
    j["height"] = height;
    j["threads"] = threads;
    j["runs"] = runs;
    j["order"] = back_to_front ? "back-to-front" : "scene";
    j["metric"] = cpu_metric ? "cpu" : "wall";
    j["lights"] = lights;
    j["layers"] = layers;
    j["configurations"] = nlohmann::json::array();
    for (const Row& r : rows) {
        nlohmann::json rj = {{"layers", r.layers}, {"lights", r.lights}, {"pipeline", r.pipeline}, {"light_culling", r.culling},
                             {"median_ms", r.median_ms}, {"min_ms", r.min_ms}, {"max_ms", r.max_ms}, {"wall_median_ms", r.wall_median_ms},
                             {"cpu_median_ms", r.cpu_median_ms}, {"fragments", r.fragments},
                             {"covered_pixels", r.covered}, {"fragments_shaded", r.fragments_shaded},
                             {"light_evaluations", r.light_evaluations}, {"bytes_read", r.bytes_read},
                             {"bytes_written", r.bytes_written}, {"gbuffer_bytes", r.gbuffer_bytes}};
        rj["pass_median_ms"] = r.pass_ms;
        j["configurations"].push_back(rj);
    }
    j["crossovers"] = nlohmann::json::array();
    for (const Crossover& c : cross)
        j["crossovers"].push_back({{"layers", c.layers}, {"light_culling", c.culling}, {"a", c.a}, {"b", c.b}, {"lights", c.lights}, {"ms", c.ms}});
    write_text_file(out + "/profile.json", j.dump(2) + "\n");

    // profile.svg and profile.html
    const std::string svg = make_svg(scene_spec, rows, layers, lights, cross, width, height, threads, cpu_metric);
    write_text_file(out + "/profile.svg", svg);
    std::ostringstream html;
    html << "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>obscura profile: " << esc(scene_spec)
         << "</title>\n<style>body{font-family:sans-serif;margin:24px;max-width:1400px}table{border-collapse:collapse;font-size:12px}"
            "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f4f4f4}td.l{text-align:left}</style></head><body>\n";
    html << "<h1>Forward vs deferred: " << esc(scene_spec) << "</h1>\n<p>" << width << "x" << height << ", " << threads
         << " thread(s), " << (cpu_metric ? "process CPU time per frame" : "wall-clock time per frame") << ", median of " << runs
         << " interleaved renders after one warm-up per configuration; triangles submitted "
         << (back_to_front ? "back to front (farthest first: forward shading's worst case)" : "in the scene's order")
         << (layered ? "; builtin:spheres seen from a low camera down its rows, so layers overlap on screen" : "") << ". Lights are added with "
            "<code>--lights N</code> (point lights with a finite range placed in the scene bounds), on top of the scene's own.</p>\n";
    html << svg;
    html << "<h2>Crossovers</h2>\n<ul>\n";
    for (const Crossover& c : cross) {
        char b[256];
        std::snprintf(b, sizeof b, "<li>layers=%d, culling %s: %s and %s cross at ~%.0f lights (%.2f ms)</li>\n", c.layers, c.culling.c_str(),
                      c.a.c_str(), c.b.c_str(), c.lights, c.ms);
        html << b;
    }
    if (cross.empty()) html << "<li>none in this sweep: one pipeline is faster at every light count</li>\n";
    html << "</ul>\n<h2>Counters</h2>\n<p>Fragments: rasterized over all geometry passes (forward-zprepass rasterizes twice). "
            "Depth complexity: fragments per covered pixel in one pass. Shaded: fragments given to shade_blinn_phong. "
            "Light evaluations: lights looped over in shading (after culling). Bytes: per-pixel buffer traffic modelled from the counts.</p>\n"
            "<table><tr><th>layers</th><th>lights</th><th>culling</th><th>pipeline</th><th>median ms</th><th>min</th><th>max</th><th>wall median</th><th>CPU median</th>"
            "<th>fragments</th><th>depth complexity</th><th>shaded</th><th>light evaluations</th><th>bytes read</th><th>bytes written</th>"
            "<th>G-buffer bytes</th><th>passes (median ms)</th></tr>\n";
    for (const Row& r : rows) {
        char b[1024];
        std::string passes;
        for (const auto& [k, v] : r.pass_ms) {
            char pb[96];
            std::snprintf(pb, sizeof pb, "%s %.2f; ", k.c_str(), v);
            passes += pb;
        }
        std::snprintf(b, sizeof b, "<tr><td>%d</td><td>%d</td><td class=l>%s</td><td class=l>%s</td><td>%.2f</td><td>%.2f</td><td>%.2f</td><td>%.2f</td><td>%.2f</td>"
                      "<td>%llu</td><td>%.2f</td><td>%llu</td><td>%llu</td><td>%llu</td><td>%llu</td><td>%llu</td><td class=l>%s</td></tr>\n",
                      r.layers, r.lights, r.culling.c_str(), r.pipeline.c_str(), r.median_ms, r.min_ms, r.max_ms, r.wall_median_ms, r.cpu_median_ms,
                      (unsigned long long)r.fragments,
                      r.covered ? double(r.pipeline == "forward-zprepass" ? r.fragments / 2 : r.fragments) / double(r.covered) : 0.0,
                      (unsigned long long)r.fragments_shaded, (unsigned long long)r.light_evaluations, (unsigned long long)r.bytes_read,
                      (unsigned long long)r.bytes_written, (unsigned long long)r.gbuffer_bytes, esc(passes).c_str());
        html << b;
    }
    html << "</table>\n</body></html>\n";
    write_text_file(out + "/profile.html", html.str());
    if (!quiet)
        std::fprintf(stderr, "obscura: %zu configurations in %.0f s; wrote %s/profile.csv, profile.json, profile.svg, profile.html\n", rows.size(),
                     wall.ms() / 1000.0, out.c_str());
    return 0;
}
}  // namespace obscura
