// The AO study from Python: the ray-traced reference, the study's error metrics, and the study
// itself with a caller's own NumPy estimators scored beside the built-in methods.
#include <pybind11/functional.h>
#include <pybind11/stl.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <optional>

#include "binding.h"
#include "apps/cli/checks.h"
#include "apps/cli/study_command.h"
#include "core/error.h"
#include "frame/scene_effects.h"
#include "report/report.h"
#include "study/study.h"

namespace obscura::python {
namespace {
std::string join_ints(const std::vector<long long>& v) {
    std::string s;
    for (long long x : v) {
        if (!s.empty()) s += ',';
        s += std::to_string(x);
    }
    return s;
}

// reference_ao: a frame whose targets are the raytraced AO and its standard error, built as
// `obscura study` builds its reference (size, camera, radius; nothing else), so the planes are
// the study's reference bit for bit.
py::tuple reference_ao(std::shared_ptr<Scene> scene, const py::object& frame_or_size, long long samples,
                       std::optional<double> radius, std::optional<long long> camera, std::optional<long long> threads) {
    if (!scene) throw py::type_error("reference_ao: scene must be an obscura.Scene");
    FrameSettings fs;
    if (py::isinstance<FrameHolder>(frame_or_size)) {
        const Frame& f = *frame_or_size.cast<const FrameHolder&>().frame;
        if (camera) throw py::value_error("reference_ao: camera= is taken from the frame; give a size to choose one");
        fs.width = f.render_width();
        fs.height = f.render_height();
        fs.camera = f.settings.camera;
        fs.ao.radius = f.settings.ao.radius;
    } else {
        py::object size = frame_or_size;
        int w = 0, h = 0;
        if (py::isinstance<py::str>(size)) {
            parse_image_size(size.cast<std::string>(), w, h);
        } else {
            if (!py::isinstance<py::sequence>(size) || py::len(size) != 2)
                throw py::type_error("reference_ao: expected an obscura.Frame or a size (width, height)");
            py::sequence s = size.cast<py::sequence>();
            parse_image_size(std::to_string(s[0].cast<long long>()) + "x" + std::to_string(s[1].cast<long long>()), w, h);
        }
        fs.width = w;
        fs.height = h;
        if (camera) fs.camera = check_setting(kCameraSetting, *camera);
        fs.ao.radius = resolve_scene_effects(*scene, {}).ao_radius;  // the AO radius of the scene's extras, as the study
    }
    if (radius) fs.ao.radius = parse_ao_radius(float_text(*radius));
    fs.ao.method = AoMethod::Raytraced;
    fs.ao.samples = check_setting(kReferenceSamplesSetting, samples);
    fs.ambient.reset();
    fs.buffers = {"AO", "AO.stderr"};
    const int n_threads = threads ? check_setting(kThreadsSetting, *threads) : tbb::info::default_concurrency();

    auto holder = std::make_shared<FrameHolder>();
    holder->scene = scene;
    holder->threads = n_threads;
    {
        py::gil_scoped_release nogil;
        tbb::task_arena arena(n_threads);
        arena.execute([&] {
            holder->frame = std::make_unique<Frame>(*scene, fs);
            check_memory(*holder->frame);
            holder->frame->render();
        });
        holder->stats = frame_stats(*holder->frame, n_threads, 0.0);
    }
    py::object owner = py::cast(holder);
    return py::make_tuple(plane_array(holder->frame->ao.ao, owner), plane_array(holder->frame->ao_stderr, owner));
}

py::dict metrics_dict(const AoErrorMetrics& m) {
    return py::dict(py::arg("rmse") = m.rmse, py::arg("mae") = m.mae, py::arg("bias") = m.bias, py::arg("over_0.1") = m.over,
                    py::arg("pixels") = m.pixels);
}

py::dict score(const py::object& ao, const py::object& reference, const py::object& mask) {
    Plane<float> e = plane_from_array(ao, "score: ao"), r = plane_from_array(reference, "score: reference");
    auto m = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>::ensure(mask);
    if (!m) throw py::type_error("score: mask: expected an array of booleans");
    if (e.width != r.width || e.height != r.height || m.ndim() != 2 || m.shape(0) != r.height || m.shape(1) != r.width)
        throw py::value_error("score: ao, reference and mask must have the same (height, width) shape");
    std::vector<uint8_t> keep(m.data(), m.data() + m.size());
    for (size_t i = 0; i < keep.size(); ++i)
        if (keep[i] && (!std::isfinite(e.data[i]) || !std::isfinite(r.data[i])))
            throw py::value_error("score: a non-finite value at pixel (" + std::to_string(i % size_t(r.width)) + ", " +
                                  std::to_string(i / size_t(r.width)) + ") inside the mask");
    return metrics_dict(ao_error_metrics(e, r, keep));
}

// A Python estimator fn(Z, N, view) as the study's CustomEstimator. Its inputs are copies made
// once (read-only, so one run cannot change the next run's input), never views into the study's
// frame, which is gone when the study returns.
CustomEstimator wrap_estimator(const std::string& name, py::function fn) {
    auto inputs = std::make_shared<py::object>();
    auto call = [name, fn, inputs](const GBuffer& gb, const View& view, float radius) -> Plane<float> {
        py::gil_scoped_acquire gil;
        if (!*inputs) {
            py::object none = py::none();
            py::array z = py::array(plane_array(gb.depth, none)).attr("copy")();
            py::array_t<float> n({gb.height, gb.width, 3});
            float* out = n.mutable_data();
            for (int c = 0; c < 3; ++c)
                for (size_t i = 0; i < size_t(gb.width) * size_t(gb.height); ++i) out[i * 3 + c] = gb.normal[c].data[i];
            for (py::array* a : {&z, static_cast<py::array*>(&n)})
                py::detail::array_proxy(a->ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            *inputs = py::make_tuple(z, n, ViewInfo{view, radius});
        }
        py::tuple args = inputs->cast<py::tuple>();
        py::object result = fn(args[0], args[1], args[2]);
        return plane_from_array(result, ("study: custom estimator '" + name + "'").c_str());
    };
    return {name, call};
}

py::list study(std::shared_ptr<Scene> scene, std::optional<std::vector<std::string>> methods,
               std::optional<std::vector<long long>> samples, std::optional<std::vector<long long>> raytraced_samples,
               std::optional<long long> reference_samples, const py::object& size, std::optional<long long> camera,
               std::optional<long long> runs, const std::string& timing, std::optional<double> ao_radius, const std::string& out,
               std::optional<long long> threads, bool quiet, std::optional<py::dict> custom,
               std::optional<std::vector<std::string>> axes) {
    if (!scene) throw py::type_error("study: scene must be an obscura.Scene");
    // The study's own command-line parser checks every option, with the flags' messages.
    std::vector<std::string> args = {"--out", out, "--timing", timing};
    if (methods && !methods->empty()) {
        std::string joined;
        for (const std::string& m : *methods) joined += (joined.empty() ? "" : ",") + m;
        args.insert(args.end(), {"--methods", joined});
    }
    if (samples) args.insert(args.end(), {"--samples", join_ints(*samples)});
    if (raytraced_samples) args.insert(args.end(), {"--raytraced-samples", join_ints(*raytraced_samples)});
    if (reference_samples) args.insert(args.end(), {"--reference-samples", std::to_string(*reference_samples)});
    if (!size.is_none()) {
        if (py::isinstance<py::str>(size)) args.insert(args.end(), {"--size", size.cast<std::string>()});
        else {
            if (!py::isinstance<py::sequence>(size) || py::len(size) != 2) throw py::type_error("study: size: expected (width, height)");
            py::sequence s = size.cast<py::sequence>();
            args.insert(args.end(), {"--size", std::to_string(s[0].cast<long long>()) + "x" + std::to_string(s[1].cast<long long>())});
        }
    }
    if (camera) args.insert(args.end(), {"--camera", std::to_string(*camera)});
    if (runs) args.insert(args.end(), {"--runs", std::to_string(*runs)});
    if (ao_radius) args.insert(args.end(), {"--ao-radius", float_text(*ao_radius)});
    if (threads) args.insert(args.end(), {"--threads", std::to_string(*threads)});
    if (quiet) args.push_back("--quiet");
    if (axes) {
        std::string joined;
        for (const std::string& a : *axes) joined += (joined.empty() ? "" : ",") + a;
        args.insert(args.end(), {"--axes", axes->empty() ? std::string("none") : joined});
    }
    StudyCommand c = parse_study_command(args);
    if (methods && methods->empty()) c.settings.methods.clear();
    if (custom)
        for (auto [k, v] : *custom) {
            if (!py::isinstance<py::str>(k)) throw py::type_error("study: custom: names must be strings");
            if (!py::isinstance<py::function>(v)) throw py::type_error("study: custom['" + k.cast<std::string>() + "'] is not callable");
            c.settings.custom.push_back(wrap_estimator(k.cast<std::string>(), v.cast<py::function>()));
        }
    const int n_threads = c.threads > 0 ? c.threads : tbb::info::default_concurrency();
    StudyResult r;
    {
        py::gil_scoped_release nogil;
        tbb::task_arena arena(n_threads);
        arena.execute([&] { r = run_study(*scene, c.settings); });
    }
    py::list rows;
    for (const StudyRow& row : r.rows) {
        py::dict d = to_python(study_row_json(row)).cast<py::dict>();  // study.json's row, with the images' paths under out
        d["custom"] = row.samples == 0;
        d["ao_png"] = out + "/" + row.ao_png;
        d["error_png"] = out + "/" + row.error_png;
        d["error_exr"] = out + "/" + row.error_exr;
        rows.append(d);
    }
    return rows;
}

const char* kReferenceDoc = R"(Returns (ao, stderr).

The ray-traced AO reference (Embree), built as `obscura study` builds its own: O (occluded
fraction, 0 = open) and its per-pixel standard error, read-only float32 (height, width) arrays.

  frame_or_size  an obscura.Frame (its size at the render resolution, camera and AO radius), or
                 a size (width, height) / 'WxH' in pixels.
  samples        rays per pixel, 1..65536. Default 1024 (the study's reference).
  radius         AO distance limit d, world units. Default None: the frame's AO radius, or the
                 scene's extras, else 5% of its bounding-sphere radius (as the study).
  camera         the scene's camera index, with a size only. Default None: the first camera.
  threads        worker threads (the result is identical for any count). Default None: all cores.
The GIL is released while it renders.)";

const char* kScoreDoc = R"(Returns a dict.

The study's error metrics (study/ ao_error_metrics) of an AO estimate against a reference over
the pixels where mask is true (e.g. frame.covered), e = ao - reference: rmse = sqrt(mean e^2),
mae = mean |e|, bias = mean e, 'over_0.1' = the fraction with |e| > 0.1, pixels = the count.
ao and reference are converted to float32 (height, width); sums are in double, in pixel order.
ValueError on shapes that differ or a non-finite value inside the mask.)";

const char* kStudyDoc = R"(Returns a list of dicts, one per row.

`obscura study` from Python: every AO method and sample count rendered, its AO pass timed and
scored against the ray-traced reference; the files (study.csv/json/svg/html, reference and
per-run images) go to `out`. Options and defaults are the command line's flags:

  methods            list of 'crytek', 'hemisphere', 'hbao', 'gtao', 'ssdo', 'raytraced'.
                     Default: all six. [] with custom=: only the custom estimators.
  samples            sample counts of the screen-space methods, 1..1024. Default [4, 8, 16, 32, 64].
  raytraced_samples  sample counts of the raytraced method. Default [1, 2, 4, ..., 256].
  reference_samples  rays per pixel of the reference, 1..65536. Default 1024.
  size               (width, height) in pixels. Default (480, 270).
  camera             the scene's camera index. Default: its first camera.
  runs               timed runs per row, after one untimed warm-up. Default 5.
  timing             'median' or 'min': the runs' statistic for ms and the Pareto front.
  ao_radius          AO distance limit d, world units. Default: the scene's extras, else 5% of the
                     scene's bounding-sphere radius (half its bounds' diagonal).
  out                output folder. Default 'out/study'.
  threads            worker threads. Default: all cores.
  axes               settings swept beyond method and samples (the command line's --axes), e.g.
                     ['step_power', 'blur']; [] for the baseline rows only. Default: the fast set.
  quiet              no progress lines on stderr. Default True (the command line's default is False).
  custom             {"name": fn}: your own estimators. fn(Z, N, view) gets the reference frame's
                     view depth Z (height, width), world normals N (height, width, 3) (read-only
                     float32 copies; Z == view.zfar where nothing is drawn) and an obscura.View
                     (with view.ao_radius), and returns O (height, width), 0 = open, 1 = occluded.
                     It is timed (wall time of the call, same statistic), scored against the same
                     reference and drawn on the same plot and Pareto front. Names: letters, digits,
                     '-', '_', not a built-in method's.

Each row: method, samples, taps, ms, median_ms, min_ms, run_ms, rmse, mae, bias, over_0.1 (=
outliers: the fraction off by more than 0.1), pixels, pareto, variant and axis ('' for the
baseline), label, custom (True for custom rows, whose samples and taps are 0), ao_png, error_png, error_exr.
The GIL is released while the built-in methods render (and taken back to call fn).)";
}  // namespace

void bind_ao(py::module_& m) {
    m.def("reference_ao", &reference_ao, py::arg("scene"), py::arg("frame_or_size"), py::kw_only(), py::arg("samples") = 1024,
          py::arg("radius") = py::none(), py::arg("camera") = py::none(), py::arg("threads") = py::none(), kReferenceDoc);
    m.def("score", &score, py::arg("ao"), py::arg("reference"), py::arg("mask"), kScoreDoc);
    m.def("study", &study, py::arg("scene"), py::kw_only(), py::arg("methods") = py::none(), py::arg("samples") = py::none(),
          py::arg("raytraced_samples") = py::none(), py::arg("reference_samples") = py::none(), py::arg("size") = py::none(),
          py::arg("camera") = py::none(), py::arg("runs") = py::none(), py::arg("timing") = "median",
          py::arg("ao_radius") = py::none(), py::arg("out") = "out/study", py::arg("threads") = py::none(),
          py::arg("quiet") = true, py::arg("custom") = py::none(), py::arg("axes") = py::none(), kStudyDoc);
}
}  // namespace obscura::python
