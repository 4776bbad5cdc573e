// The obscura Python module: load a scene, render a frame, read every buffer as a NumPy array.
// Every option is checked by the command line's own checks (apps/cli/checks.h: each setting's
// flag, range and parser stated once), so a value is accepted, refused and rounded exactly as
// the flag of the same name would be; the frame is built, rendered and reported by the same code
// (frame/, report/), so its buffers are bit-identical to the command line's files.
#include <pybind11/stl.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <mutex>
#include <optional>

#include "binding.h"
#include "apps/cli/checks.h"
#include "core/error.h"
#include "core/timer.h"
#include "frame/scene_effects.h"
#include "report/report.h"
#include "scene/uri_policy.h"

namespace obscura::python {

std::vector<BufferPlane> buffer_planes(const Frame& frame) {
    // The order and names of write_gbuffer_exr (gbuffer/gbuffer_io.cpp): the channel table's
    // allocated channels, then the frame's extra planes.
    std::vector<BufferPlane> out;
    const GBuffer& gb = frame.gb;
    for (const ChannelInfo& info : gbuffer_channels()) {
        if (!gb.allocated.has(info.channel)) continue;
        for (size_t k = 0; k < info.exr_names.size(); ++k) {
            BufferPlane b;
            b.exr_name = info.exr_names[k];
            b.u = gb.uint_plane(info.channel);
            if (!b.u) b.f = gb.float_plane(info.channel, int(k));
            if (b.f && b.f->empty()) continue;  // compact, no buffers asked for: not decoded (Frame::render)
            out.push_back(b);
        }
    }
    for (const ExtraPlane& e : frame.extra_planes()) out.push_back({e.exr_name, e.plane, nullptr});
    return out;
}

Plane<float> plane_from_array(const py::handle& obj, const char* what) {
    auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(obj);
    if (!a) throw py::type_error(std::string(what) + ": expected an array of numbers");
    if (a.ndim() != 2) throw py::value_error(std::string(what) + ": expected a 2-D (height, width) array, got " +
                                             std::to_string(a.ndim()) + " dimension(s)");
    Plane<float> p(int(a.shape(1)), int(a.shape(0)));
    std::copy(a.data(), a.data() + p.data.size(), p.data.begin());
    return p;
}

std::string float_text(double v) { return py::repr(py::float_(v)).cast<std::string>(); }

py::object to_python(const nlohmann::json& j) { return py::module_::import("json").attr("loads")(j.dump()); }

namespace {
// size=(w, h) or "WxH", through the check of --size.
void read_size(const py::object& size, int& width, int& height) {
    if (py::isinstance<py::str>(size)) {
        parse_image_size(size.cast<std::string>(), width, height);
        return;
    }
    if (!py::isinstance<py::sequence>(size) || py::len(size) != 2)
        throw py::type_error("size: expected (width, height) or 'WxH', got " + py::repr(size).cast<std::string>());
    py::sequence s = size.cast<py::sequence>();
    if (!py::isinstance<py::int_>(s[0]) || !py::isinstance<py::int_>(s[1]))
        throw py::type_error("size: expected two whole numbers (width, height)");
    parse_image_size(std::to_string(s[0].cast<long long>()) + "x" + std::to_string(s[1].cast<long long>()), width, height);
}

std::shared_ptr<FrameHolder> render(std::shared_ptr<Scene> scene, const py::object& size, const std::string& pipeline,
                                    std::optional<std::string> ao, std::optional<long long> ao_samples,
                                    std::optional<double> ao_radius, const py::object& ao_guard_band, long long ao_hybrid_rays, long long ao_layers,
                                    std::optional<double> ao_layer_separation, std::optional<double> ao_thickness, long long lights, const std::string& light_culling,
                                    long long ssaa, std::optional<std::vector<std::string>> buffers,
                                    std::optional<long long> threads, std::optional<long long> camera,
                                    std::optional<double> ambient, bool no_default_light, bool no_cull, bool check_finite,
                                    std::optional<double> ao_target_error, std::optional<long long> ao_max_samples,
                                    const std::string& ao_resolution, const std::string& gbuffer_format) {
    if (!scene) throw py::type_error("render: scene must be an obscura.Scene (from obscura.load_scene)");
    FrameSettings fs;
    EffectOverrides effects;  // what the keywords give wins over the scene's extras
    read_size(size, fs.width, fs.height);
    fs.pipeline = parse_pipeline_flag(pipeline);
    fs.gbuffer_format = parse_gbuffer_format_flag(gbuffer_format);
    check_gbuffer_format(fs.gbuffer_format, fs.pipeline);
    if (ao) effects.ao = parse_ao_method_flag("--ao", *ao);
    if (ao_samples) effects.ao_samples = parse_ao_samples(std::to_string(*ao_samples));
    if (ao_radius) effects.ao_radius = parse_ao_radius(float_text(*ao_radius));
    fs.ao.layers = check_setting(kAoLayersSetting, ao_layers);
    if (ao_layer_separation) fs.ao.layer_separation = parse_ao_length("--ao-layer-separation", float_text(*ao_layer_separation));
    if (ao_thickness) fs.ao.thickness = parse_ao_length("--ao-thickness", float_text(*ao_thickness));
    if (py::isinstance<py::str>(ao_guard_band))
        fs.ao.guard_band = parse_ao_guard_band(ao_guard_band.cast<std::string>());
    else if (py::isinstance<py::int_>(ao_guard_band) && !py::isinstance<py::bool_>(ao_guard_band))
        fs.ao.guard_band = parse_ao_guard_band(std::to_string(ao_guard_band.cast<long long>()));
    else
        throw py::type_error("ao_guard_band: expected 'auto' or a whole number of pixels");
    fs.ao.hybrid_rays = check_setting(kAoHybridRaysSetting, ao_hybrid_rays);
    fs.extra_lights = check_setting(kLightsSetting, lights);
    fs.light_culling = parse_light_culling_flag(light_culling);
    fs.ssaa = check_setting(kSsaaSetting, ssaa);
    if (buffers) {
        check_buffer_names(*buffers);
        fs.buffers = buffers->empty() ? std::vector<std::string>{"all"} : *buffers;
    }
    const int n_threads = threads ? check_setting(kThreadsSetting, *threads) : tbb::info::default_concurrency();
    if (camera) fs.camera = check_setting(kCameraSetting, *camera);
    if (ambient) effects.ambient = vec3(parse_ambient(float_text(*ambient)));
    fs.default_light = !no_default_light;
    fs.no_cull = no_cull;
    fs.check_finite = check_finite;
    if (ao_target_error) fs.ao.target_error = parse_ao_target_error(float_text(*ao_target_error));
    if (ao_max_samples) fs.ao.max_samples = check_setting(kAoMaxSamplesSetting, *ao_max_samples);
    check_ao_samples(effects.ao, effects.ao_samples);
    check_adaptive_ao(effects.ao, ao_target_error.has_value(), ao_max_samples.has_value());
    fs.ao.resolution = parse_ao_resolution_flag(ao_resolution);
    resolve_scene_effects(*scene, effects).apply_to(fs);

    auto holder = std::make_shared<FrameHolder>();
    holder->scene = scene;
    holder->threads = n_threads;
    holder->buffers_requested = buffers.has_value();
    {
        py::gil_scoped_release nogil;
        // An arena of its own, not tbb::global_control (process-wide): two Python threads may
        // render at once with different thread counts.
        tbb::task_arena arena(n_threads);
        double render_ms = 0.0;
        arena.execute([&] {
            Stopwatch clock;
            holder->frame = std::make_unique<Frame>(*scene, fs);
            check_memory(*holder->frame);
            holder->frame->render();
            render_ms = clock.ms();
        });
        holder->stats = frame_stats(*holder->frame, n_threads, render_ms);
    }
    return holder;
}

const char* kRenderDoc = R"(Returns a Frame.

Renders one frame of `scene`, exactly as `obscura render` with the flags of the same names
(bit-identical buffers). The GIL is released while the frame renders.

  size              (width, height) in pixels, or 'WxH'; each side 1..16384. Default (1280, 720).
  pipeline          'deferred' (default), 'forward' (shade at the depth test), or
                    'forward-zprepass' (depth pre-pass, then shade exactly the visible fragments).
  gbuffer_format    'full' (default, float channels) or 'compact' (octahedral 16-bit N, 8-bit sRGB
                    albedo and specular, 8-bit shininess; pipeline='deferred' only). The buffers
                    hold the decoded values the shading reads.
  ao                ambient-occlusion method: 'none', 'crytek', 'hemisphere', 'hbao', 'gtao',
                    'ssdo', 'raytraced', 'hybrid'. Default None: the scene's extras, else 'none'.
  ao_samples        AO samples per pixel, 1..1024 (ao='raytraced': 1..65536). Default None: the
                    scene's extras, else 16.
  ao_radius         distance limit d of the AO integral, world units (metres for glTF), > 0.
                    Default None: the scene's extras, else 5% of its bounding-sphere radius.
  ao_layers         depth layers the screen-space AO methods read, 1 or 2 (the deep G-buffer's
                    second layer, buffers Z2 and N2; not with pipeline='forward'). Default 1.
  ao_layer_separation  minimum view-depth gap from the first layer to the second, world units,
                    > 0. Default None: a quarter of the AO radius.
  ao_thickness      occluder thickness assumed behind every depth-buffer surface, world units,
                    > 0. Default None: off (surfaces infinitely thick).
  ao_guard_band     'auto' or pixels 0..256 rasterised beyond each edge for the screen-space AO's
                    taps (--ao-guard-band; ignored by 'raytraced' and 'hybrid', whose rays see
                    off screen). Default 0: none.
  ao_hybrid_rays    ao='hybrid': rays per low-confidence pixel, 1..65536. Default 64.
  ao_resolution     'full' (default), 'half' or 'quarter': screen-space AO on planes 2 or 4 times
                    smaller per side, upsampled with the depth and normals.
  lights            number of point lights added inside the scene's bounds (seeded), 0..65536.
                    Default 0.
  light_culling     'none' (default), 'tiled' (16x16-pixel tiles with depth bounds), 'clustered'
                    (32x32 tiles x 32 depth slices).
  ssaa              K: render K x K samples per pixel and box-filter them, 1..16. Default 1.
  buffers           list of buffer names to produce besides the beauty image (obscura.buffer_names()),
                    or ['all']; [] means all, as a bare --buffers. Default None: only what the beauty
                    image needs (Frame.buffers then holds those planes, and write() no buffers.exr).
  threads           worker threads, 1..1024; the result is identical for any count. Default None:
                    all cores.
  camera            index of the scene's camera, 0-based. Default None: its first camera, else one
                    framing the scene.
  ambient           ambient light L_a (grey, linear radiance), >= 0. Default None: the scene's
                    (0.15 for glTF/OBJ).
  no_default_light  True: do not add a key light to a scene without lights. Default False.
  ao_target_error   with ao='raytraced': adaptive, rays per pixel until the standard error of O is
                    <= this (writes the AO.rays buffer). Default None: off, ao_samples rays.
  ao_max_samples    the adaptive mode's cap on rays per pixel, 32..65536. Default None: 1024.
  no_cull           True: run every pass and allocate every channel. Default False.
  check_finite      True: after every pass, raise obscura.Error naming the pass and pixel of any
                    NaN or Inf. Default False.

Raises obscura.Error for what the command line reports as bad input (the message names the file
or the problem, as `obscura render` prints it), ValueError for an option out of range (with the
flag's message), TypeError for an option of the wrong type.)";

const char* kLoadSceneDoc = R"(Returns a Scene.

Loads a .gltf, .glb or .obj file, or a built-in scene 'builtin:NAME[?key=value&...]'
(obscura.builtin_names()). Raises obscura.Error naming the file and the problem on bad input.
The GIL is released while the scene loads.

  allow_external_uris  bool, default False: let the file's buffer and image URIs name files
                       outside its folder (the command line's --allow-external-uris). A FIFO,
                       a device or a folder is refused either way.)";
}  // namespace
}  // namespace obscura::python

PYBIND11_MODULE(obscura, m) {
    using namespace obscura;
    using namespace obscura::python;
    m.doc() = R"(Obscura from Python: a CPU software deferred renderer whose every buffer is a NumPy array.

    scene = obscura.load_scene("builtin:cornell")
    frame = obscura.render(scene, size=(320, 180), ao="gtao", buffers=["all"])
    frame.buffers["N.X"]       # read-only float32 (h, w) array over the frame's memory
    frame.buffer("N")          # (h, w, 3) copy
    frame.write("out")         # beauty.exr, buffers.exr, stats.json, index.html as the command line

Functions: load_scene, render, reference_ao, score, study, buffer_names, builtin_names.)";

    static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
    error.doc() = "Bad input or output: the message is the command line's (it names the file and the problem).";
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const UsageError& e) {  // a bad option: what the command line calls a bad flag
            PyErr_SetString(PyExc_ValueError, e.what());
        } catch (const Error& e) {
            error(e.what());
        }
    });

    py::class_<Scene, std::shared_ptr<Scene>>(m, "Scene", "A loaded scene (read-only): counts and bounds; pass it to render().")
        .def_property_readonly("name", [](const Scene& s) { return s.name; }, "the file or builtin:NAME it came from")
        .def_property_readonly("triangles", &Scene::triangle_count, "number of triangles")
        .def_property_readonly("materials", [](const Scene& s) { return s.materials.size(); }, "number of materials")
        .def_property_readonly("lights", [](const Scene& s) { return s.lights.size(); },
                               "number of the scene's own lights (render() may add a key light and lights=N)")
        .def_property_readonly("cameras", [](const Scene& s) { return s.cameras.size(); }, "number of cameras")
        .def_property_readonly("bounds", [](const Scene& s) {
                dvec3 lo, hi;
                s.bounds(lo, hi);
                return py::make_tuple(py::make_tuple(lo.x, lo.y, lo.z), py::make_tuple(hi.x, hi.y, hi.z));
            }, "((xmin, ymin, zmin), (xmax, ymax, zmax)) of all vertices, world units")
        .def("__repr__", [](const Scene& s) {
            return "<obscura.Scene '" + s.name + "': " + std::to_string(s.triangle_count()) + " triangles, " +
                   std::to_string(s.materials.size()) + " materials, " + std::to_string(s.lights.size()) + " lights, " +
                   std::to_string(s.cameras.size()) + " cameras>";
        });

    py::class_<ViewInfo>(m, "View", "The camera as the screen passes see it. View space: x right, y up, z = depth along "
                                    "the viewing direction (the Z buffer). Read-only.")
        .def_property_readonly("width", [](const ViewInfo& v) { return v.view.width; }, "pixels")
        .def_property_readonly("height", [](const ViewInfo& v) { return v.view.height; }, "pixels")
        .def_property_readonly("eye", [](const ViewInfo& v) { return py::make_tuple(v.view.eye.x, v.view.eye.y, v.view.eye.z); },
                               "camera position, world units")
        .def_property_readonly("world_to_view", [](const ViewInfo& v) {
                py::array_t<float> r({3, 3});
                auto a = r.mutable_unchecked<2>();
                const vec3 rows[3] = {v.view.right, v.view.up, v.view.forward};
                for (int i = 0; i < 3; ++i)
                    for (int k = 0; k < 3; ++k) a(i, k) = rows[i][k];
                return r;
            }, "3x3 rotation (rows: right, up, forward) taking world directions, e.g. N, to view space")
        .def_property_readonly("tan_half_x", [](const ViewInfo& v) { return v.view.tan_half_x; }, "tan of half the horizontal field of view")
        .def_property_readonly("tan_half_y", [](const ViewInfo& v) { return v.view.tan_half_y; }, "tan of half the vertical field of view")
        .def_property_readonly("znear", [](const ViewInfo& v) { return v.view.znear; }, "near plane, world units")
        .def_property_readonly("zfar", [](const ViewInfo& v) { return v.view.zfar; },
                               "the Z of pixels no triangle covers (beyond the whole scene), world units")
        .def_property_readonly("ao_radius", [](const ViewInfo& v) { return v.ao_radius; },
                               "the AO distance limit d of the frame or study, world units")
        .def("__repr__", [](const ViewInfo& v) {
            return "<obscura.View " + std::to_string(v.view.width) + "x" + std::to_string(v.view.height) + ">";
        });

    m.def("load_scene", [](const std::string& spec, bool allow_external_uris) {
            py::gil_scoped_release nogil;
            // The URI policy is process-wide (the command line's --allow-external-uris), so loads
            // take turns: each sees the setting it asked for, and restores the default after.
            static std::mutex loading;
            std::lock_guard<std::mutex> one_at_a_time(loading);
            set_allow_external_uris(allow_external_uris);
            try {
                auto scene = std::make_shared<Scene>(load_scene(spec));
                set_allow_external_uris(false);
                return scene;
            } catch (...) {
                set_allow_external_uris(false);
                throw;
            }
        }, py::arg("path_or_builtin"), py::kw_only(), py::arg("allow_external_uris") = false, kLoadSceneDoc);
    m.def("builtin_names", [] {
            std::vector<std::string> n;
            for (const std::string& b : builtin_names()) n.push_back("builtin:" + b);
            return n;
        }, "The built-in scenes, as load_scene() takes them.");
    m.def("buffer_names", [] {
            py::list out;
            for (const BufferInfo& b : buffer_names())
                out.append(py::dict(py::arg("name") = b.name, py::arg("exr_names") = b.exr_names,
                                    py::arg("description") = b.description));
            return out;
        }, "Every buffer a frame can produce, in buffers.exr order: name (for buffers=[...]), its EXR channel names, "
           "description.");

    m.def("option_ranges", [] {
            // The one table of the whole-number options (ssao/ao_settings.h, frame/frame.h), by keyword.
            py::dict d;
            auto add = [&](const char* keyword, const IntRange& r) { d[keyword] = py::make_tuple(r.lo, r.hi); };
            add("ao_samples", kAoSamplesRange);
            add("ao_samples (raytraced)", kAoRaysRange);
            add("ao_hybrid_rays", kAoHybridRaysRange);
            add("ao_max_samples", kAoMaxSamplesRange);
            add("ao_layers", kAoLayersRange);
            add("ao_guard_band", kAoGuardBandRange);
            add("lights", kLightsRange);
            add("ssaa", kSsaaRange);
            add("threads", kThreadsSetting);
            add("camera", kCameraSetting);
            return d;
        }, "Each whole-number keyword of render() with its range (lo, hi), inclusive: the ranges the command line's "
           "flags and the renderer use. ao_samples has one range for the screen-space methods and one for raytraced.");
    bind_frame(m);
    m.def("render", &render, py::arg("scene"), py::kw_only(), py::arg("size") = py::make_tuple(1280, 720),
          py::arg("pipeline") = "deferred", py::arg("ao") = py::none(), py::arg("ao_samples") = py::none(),
          py::arg("ao_radius") = py::none(), py::arg("ao_guard_band") = 0, py::arg("ao_hybrid_rays") = 64, py::arg("ao_layers") = 1,
          py::arg("ao_layer_separation") = py::none(), py::arg("ao_thickness") = py::none(), py::arg("lights") = 0, py::arg("light_culling") = "none", py::arg("ssaa") = 1,
          py::arg("buffers") = py::none(), py::arg("threads") = py::none(), py::arg("camera") = py::none(),
          py::arg("ambient") = py::none(), py::arg("no_default_light") = false, py::arg("no_cull") = false,
          py::arg("check_finite") = false, py::arg("ao_target_error") = py::none(), py::arg("ao_max_samples") = py::none(),
          py::arg("ao_resolution") = "full", py::arg("gbuffer_format") = "full", kRenderDoc);
    bind_ao(m);
}
