// The obscura Python module: load a scene, render a frame, read every buffer as a NumPy array.
// render()'s keywords are the command line's option table (apps/cli/render_options.h): each
// value becomes its flag's text and is read by the flag's own code (apps/cli/checks.h), so a
// value is accepted, refused and rounded exactly as the flag of the same name would be; the frame is built, rendered and reported by the same code
// (frame/, report/), so its buffers are bit-identical to the command line's files.
#include <pybind11/eval.h>
#include <pybind11/stl.h>
#include <tbb/info.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <mutex>
#include <optional>

#include "binding.h"
#include "apps/cli/checks.h"
#include "apps/cli/render_options.h"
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

// A keyword's value as its flag's text (std::nullopt: not given, as None or False), refusing a
// value of the wrong type with TypeError naming the keyword. The text then goes through the
// flag's own reading (RenderOption::apply), so the two are accepted and refused alike.
std::optional<std::string> option_text(const RenderOption& o, const py::handle& value) {
    const std::string& kw = o.keyword;
    if (value.is_none()) return std::nullopt;
    const bool is_bool = py::isinstance<py::bool_>(value);
    // An int, or what indexes like one (NumPy's integers), never a bool.
    const bool is_whole = !is_bool && PyIndex_Check(value.ptr());
    auto whole_number = [&] {
        if (!is_whole) throw py::type_error(kw + ": expected a whole number, got " + py::repr(value).cast<std::string>());
        return std::string(py::str(py::int_(py::reinterpret_borrow<py::object>(value))));
    };
    switch (o.kind) {
    case OptionKind::Switch:
        if (!is_bool) throw py::type_error(kw + ": expected True or False, got " + py::repr(value).cast<std::string>());
        return value.cast<bool>() ? std::optional<std::string>("") : std::nullopt;
    case OptionKind::Int:
        return whole_number();
    case OptionKind::IntOrAuto:
        if (py::isinstance<py::str>(value)) return value.cast<std::string>();
        if (!is_whole) throw py::type_error(kw + ": expected 'auto' or a whole number of pixels");
        return whole_number();
    case OptionKind::Number:
        if (is_bool || !(py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value) || py::hasattr(value, "__float__")))
            throw py::type_error(kw + ": expected a number, got " + py::repr(value).cast<std::string>());
        return float_text(value.cast<double>());
    case OptionKind::Size: {
        int width = 0, height = 0;
        read_size(py::reinterpret_borrow<py::object>(value), width, height);
        return std::to_string(width) + "x" + std::to_string(height);
    }
    case OptionKind::BufferList: {
        if (py::isinstance<py::str>(value) || !py::isinstance<py::sequence>(value))
            throw py::type_error(kw + ": expected a list of buffer names, got " + py::repr(value).cast<std::string>());
        std::vector<std::string> names;
        for (const py::handle& item : value) {
            if (!py::isinstance<py::str>(item)) throw py::type_error(kw + ": expected buffer names (str), got " + py::repr(item).cast<std::string>());
            names.push_back(item.cast<std::string>());
        }
        check_buffer_names(names);  // before joining: a name is never split at a comma
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ",") + n;
        return list;  // empty: all, as a bare --buffers
    }
    case OptionKind::Choice:
    case OptionKind::Text:
        if (!py::isinstance<py::str>(value)) throw py::type_error(kw + ": expected a str, got " + py::repr(value).cast<std::string>());
        return value.cast<std::string>();
    }
    return std::nullopt;
}

// render(scene, **keywords): each keyword is render_options()'s, read by its flag's apply.
std::shared_ptr<FrameHolder> render(const py::object& scene_object, const py::kwargs& keywords) {
    if (!py::isinstance<Scene>(scene_object)) throw py::type_error("render: scene must be an obscura.Scene (from obscura.load_scene)");
    auto scene = scene_object.cast<std::shared_ptr<Scene>>();
    for (const auto& item : keywords) {
        const std::string name = py::str(item.first);
        if (!find_render_option_by_keyword(name))
            throw py::type_error("render() got an unexpected keyword argument '" + name + "' (see help(obscura.render))");
    }
    RenderCommand command = default_render_command("render");
    for (const RenderOption& o : render_options()) {  // in the table's order, whatever the call's
        if (o.keyword.empty() || !keywords.contains(o.keyword.c_str())) continue;
        if (std::optional<std::string> text = option_text(o, keywords[o.keyword.c_str()])) o.apply(command, *text);
    }
    finish_render_command(command);
    FrameSettings fs = command.frame;
    resolve_scene_effects(*scene, command.effects).apply_to(fs);
    const int n_threads = command.common.threads > 0 ? command.common.threads : tbb::info::default_concurrency();

    auto holder = std::make_shared<FrameHolder>();
    holder->scene = scene;
    holder->threads = n_threads;
    holder->buffers_requested = command.write_buffers;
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

// render()'s docstring: its signature and keywords from the option table (render_options.h).
std::string render_doc() {
    return render_options_signature() + R"(

Returns a Frame.

Renders one frame of `scene`, exactly as `obscura render` with the flags of the same names
(bit-identical buffers). The GIL is released while the frame renders. Each keyword below is the
flag it names, read and checked by the same code; obscura.render_options() lists them as data.
buffers=[...] takes names from obscura.buffer_names() ([] or ['all']: every buffer); without it,
only what the beauty image needs (Frame.buffers then holds those planes, and write() no buffers.exr).

)" + render_options_docstring() + R"(
Raises obscura.Error for what the command line reports as bad input (the message names the file
or the problem, as `obscura render` prints it), ValueError for an option out of range (with the
flag's message), TypeError for an option of the wrong type or a keyword render() does not take.)";
}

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
            // The whole-number options of the option table (their ranges are ssao/ao_settings.h's
            // and frame/frame.h's), by keyword; ao_samples has a second range, raytraced's rays.
            py::dict d;
            for (const RenderOption& o : render_options())
                if (o.range && !o.keyword.empty()) d[o.keyword.c_str()] = py::make_tuple(o.range->lo, o.range->hi);
            d["ao_samples (raytraced)"] = py::make_tuple(kAoRaysRange.lo, kAoRaysRange.hi);
            return d;
        }, "Each whole-number keyword of render() with its range (lo, hi), inclusive: the ranges the command line's "
           "flags and the renderer use. ao_samples has one range for the screen-space methods and one for raytraced.");
    m.def("render_options", [] {
            py::list out;
            for (const RenderOption& o : render_options()) {
                py::object range = o.range ? py::object(py::make_tuple(o.range->lo, o.range->hi)) : py::object(py::none());
                py::object python_default = o.keyword.empty() ? py::object(py::none()) : py::eval(o.python_default);
                out.append(py::dict(py::arg("flag") = o.flag, py::arg("keyword") = o.keyword.empty() ? py::object(py::none()) : py::str(o.keyword),
                                    py::arg("metavar") = o.metavar, py::arg("group") = o.group, py::arg("default") = python_default,
                                    py::arg("default_text") = o.default_text, py::arg("range") = range,
                                    py::arg("range_text") = o.range_text, py::arg("unit") = o.unit, py::arg("choices") = o.choices,
                                    py::arg("needs") = o.needs, py::arg("help") = o.help));
            }
            return out;
        }, "The option table (apps/cli/render_options.h) that makes render()'s keywords, `obscura render`'s flags and "
           "--help: one dict per option: flag, keyword (None: command line only), metavar, group, default (render()'s), "
           "default_text (--help's words), range (lo, hi) or None, range_text, unit, choices, needs (flags it needs to "
           "apply), help.");
    bind_frame(m);
    {
        // The signature line is the table's (render_options_signature), not pybind11's "**kwargs".
        py::options options;
        options.disable_function_signatures();
        static const std::string doc = render_doc();
        m.def("render", &render, py::arg("scene"), doc.c_str());
    }
    bind_ao(m);
}
