// obscura.Frame: a rendered frame's buffers as NumPy arrays over its memory, its stats, plan,
// --pixel report and files.
#include <pybind11/stl.h>

#include <algorithm>
#include <sstream>

#include "binding.h"
#include "core/error.h"
#include "report/report.h"

namespace obscura::python {
namespace {
const Frame& frame_of(const FrameHolder& h) { return *h.frame; }

py::dict buffers(const py::object& self) {
    const Frame& f = frame_of(self.cast<const FrameHolder&>());
    py::dict out;
    for (const BufferPlane& b : buffer_planes(f))
        out[py::str(b.exr_name)] = b.u ? plane_array(*b.u, self) : plane_array(*b.f, self);
    return out;
}

// A buffer by its --buffers name (its EXR channels stacked as the last axis) or one EXR channel.
py::array buffer(const py::object& self, const std::string& name) {
    const Frame& f = frame_of(self.cast<const FrameHolder&>());
    const std::vector<BufferPlane> planes = buffer_planes(f);
    auto find = [&](const std::string& exr) -> const BufferPlane* {
        for (const BufferPlane& b : planes)
            if (b.exr_name == exr) return &b;
        return nullptr;
    };
    std::vector<std::string> exr_names;
    for (const BufferInfo& info : buffer_names())
        if (info.name == name) exr_names = info.exr_names;
    if (exr_names.empty() && find(name)) exr_names = {name};
    if (exr_names.empty()) {
        std::string known;
        for (const BufferInfo& info : buffer_names()) known += (known.empty() ? "" : ", ") + info.name;
        throw py::value_error("unknown buffer '" + name + "' (buffers: " + known + ")");
    }
    std::vector<const BufferPlane*> found;
    for (const std::string& e : exr_names) {
        const BufferPlane* b = find(e);
        if (!b) {
            std::string have;
            for (const BufferPlane& p : planes) have += (have.empty() ? "" : ", ") + p.exr_name;
            throw py::key_error("buffer '" + name + "' was not produced by this frame (ask for it with buffers=['" + name +
                                "']); it has: " + have);
        }
        found.push_back(b);
    }
    if (found.size() == 1) return found[0]->u ? plane_array(*found[0]->u, self) : plane_array(*found[0]->f, self);
    const int w = f.gb.width, h = f.gb.height, k = int(found.size());
    auto copy = [&](auto tag) {
        using T = decltype(tag);
        py::array_t<T> a({h, w, k});
        T* out = a.mutable_data();
        for (int c = 0; c < k; ++c) {
            const T* in;
            if constexpr (std::is_same_v<T, uint32_t>) in = found[c]->u->data.data();
            else in = found[c]->f->data.data();
            for (size_t i = 0; i < size_t(w) * size_t(h); ++i) out[i * k + c] = in[i];
        }
        return py::array(std::move(a));
    };
    return found[0]->u ? copy(uint32_t{}) : copy(float{});
}

py::array beauty(const FrameHolder& h) {
    const Frame& f = frame_of(h);
    const int w = f.settings.width, ht = f.settings.height;
    py::array_t<float> a({ht, w, 3});
    float* out = a.mutable_data();
    for (int c = 0; c < 3; ++c)
        for (size_t i = 0; i < size_t(w) * size_t(ht); ++i) out[i * 3 + c] = f.beauty[c].data[i];
    return a;
}

py::array covered(const FrameHolder& h) {
    const Frame& f = frame_of(h);
    if (f.gb.depth.empty())  // plain forward shading keeps no depth plane unless a buffer is asked for
        throw py::key_error("this frame has no Z plane (pipeline 'forward' without buffers): render with buffers=['Z']");
    py::array_t<bool> a({f.gb.height, f.gb.width});
    bool* out = a.mutable_data();
    for (size_t i = 0; i < size_t(f.gb.width) * size_t(f.gb.height); ++i) out[i] = f.gb.covered(i);
    return a;
}

py::dict plan(const FrameHolder& h) {
    const Frame& f = frame_of(h);
    py::list passes, resources;
    for (const PassReport& p : f.graph.pass_reports())
        passes.append(py::dict(py::arg("name") = p.name, py::arg("reads") = p.reads, py::arg("writes") = p.writes,
                               py::arg("live") = p.live, py::arg("reason") = p.reason));
    for (const ResourceReport& r : f.graph.resource_reports())
        resources.append(py::dict(py::arg("name") = r.name, py::arg("type") = r.type,
                                  py::arg("bytes_per_pixel") = r.bytes_per_pixel, py::arg("live") = r.live,
                                  py::arg("imported") = r.imported, py::arg("target") = r.target,
                                  py::arg("description") = r.description));
    return py::dict(py::arg("text") = plan_text(f), py::arg("passes") = passes, py::arg("resources") = resources,
                    py::arg("gbuffer_bytes") = f.gbuffer_bytes(), py::arg("frame_bytes") = f.total_bytes(),
                    py::arg("rules") = frame_rules());
}

// The --pixel report: its text, split into the passes' sections, and the pixel's buffer values.
py::dict pixel(const py::object& self, int x, int y) {
    const Frame& f = frame_of(self.cast<const FrameHolder&>());
    if (x < 0 || y < 0 || x >= f.settings.width || y >= f.settings.height)
        throw py::value_error("--pixel " + std::to_string(x) + "," + std::to_string(y) + " is outside the " +
                              std::to_string(f.settings.width) + "x" + std::to_string(f.settings.height) + " image");
    std::string text;
    {
        py::gil_scoped_release nogil;
        text = f.inspect_pixel(x, y);
    }
    py::list sections;
    std::string header;
    std::istringstream lines(text);
    py::dict current;
    py::list current_lines;
    for (std::string line; std::getline(lines, line);) {
        if (line.size() > 1 && line[0] == '[' && line.find(']') != std::string::npos) {
            const size_t close = line.find(']');
            current = py::dict();
            current_lines = py::list();
            current["pass"] = line.substr(1, close - 1);
            current["summary"] = close + 2 <= line.size() ? line.substr(std::min(line.size(), close + 2)) : std::string();
            current["lines"] = current_lines;
            sections.append(current);
        } else if (!line.empty()) {
            if (sections.empty()) header += (header.empty() ? "" : "\n") + line;
            else current_lines.append(line.substr(line.find_first_not_of(' ')));
        }
    }
    py::dict values;
    const size_t i = size_t(y) * size_t(f.gb.width) + size_t(x);
    if (f.settings.ssaa == 1)
        for (const BufferPlane& b : buffer_planes(f)) {
            if (b.u) values[py::str(b.exr_name)] = b.u->data[i];
            else values[py::str(b.exr_name)] = b.f->data[i];
        }
    const size_t o = size_t(y) * size_t(f.settings.width) + size_t(x);
    return py::dict(py::arg("x") = x, py::arg("y") = y, py::arg("text") = text, py::arg("header") = header,
                    py::arg("sections") = sections, py::arg("buffers") = values,
                    py::arg("beauty") = py::make_tuple(f.beauty[0].data[o], f.beauty[1].data[o], f.beauty[2].data[o]));
}

void write(const FrameHolder& h, const std::string& dir, bool inspect, std::optional<bool> buffers) {
    py::gil_scoped_release nogil;
    write_frame_files(dir, frame_of(h), h.stats, buffers.value_or(h.buffers_requested), inspect);
}
}  // namespace

void bind_frame(py::module_& m) {
    py::class_<FrameHolder, std::shared_ptr<FrameHolder>>(m, "Frame", "A rendered frame (from obscura.render). Read-only.")
        .def_property_readonly("buffers", &buffers,
            "dict: EXR channel name (as in buffers.exr: 'Z', 'N.X', 'albedo.R', 'id', 'AO', ...) -> read-only NumPy array "
            "of shape (height, width), float32 (uint32 for id and overdraw), over the frame's own memory. The arrays keep "
            "the frame alive. Holds every plane buffers.exr would: the requested buffers and what shading used. With "
            "ssaa=K the planes are K x K the size.")
        .def("buffer", &buffer, py::arg("name"),
             "buffer(name) -> array. A buffer by its buffers=[...] name: (height, width, components) for several "
             "components ('N', 'P', 'albedo', 'SSDO.direct': a copy, channels in EXR order), (height, width) for one "
             "(a read-only view, as in .buffers). An EXR channel name ('N.X') also works. ValueError for an unknown "
             "name, KeyError for a buffer this frame did not produce.")
        .def_property_readonly("beauty", &beauty, "(height, width, 3) float32 copy of the beauty image, linear radiance "
                                                  "(beauty.exr; beauty.png is its tonemapped sRGB)")
        .def_property_readonly("covered", &covered,
                               "(height, width) bool: pixels a triangle covers (Z < view.zfar): the mask the AO study scores over. "
                               "KeyError for a frame without a Z plane (pipeline='forward' without buffers)")
        .def_property_readonly("stats", [](const FrameHolder& h) { return to_python(h.stats); },
                               "dict: stats.json (sizes, pipeline, AO, render_ms, every pass's ms and counters, culled passes, "
                               "channels)")
        .def_property_readonly("view", [](const FrameHolder& h) { return ViewInfo{h.frame->view, h.frame->settings.ao.radius}; },
                               "the frame's obscura.View")
        .def_property_readonly("width", [](const FrameHolder& h) { return h.frame->settings.width; }, "pixels")
        .def_property_readonly("height", [](const FrameHolder& h) { return h.frame->settings.height; }, "pixels")
        .def("plan", &plan,
             "plan() -> dict: what `obscura plan` prints for this frame ('text'), and its parts: passes (name, reads, writes, "
             "live, reason), resources (name, type, bytes_per_pixel, live, imported, target, description), gbuffer_bytes, "
             "frame_bytes, rules.")
        .def("pixel", &pixel, py::arg("x"), py::arg("y"),
             "pixel(x, y) -> dict: what `--pixel X,Y` prints ('text'), split into 'header' and 'sections' (pass, summary, "
             "lines), with the pixel's 'buffers' values (EXR name -> value; without ssaa) and 'beauty' (r, g, b). "
             "x, y in pixels from the top left.")
        .def("write", &write, py::arg("dir"), py::arg("inspect") = true, py::arg("buffers") = py::none(),
             "write(dir, inspect=True, buffers=None): the files `obscura render --out DIR` writes: beauty.exr, beauty.png, "
             "stats.json; buffers.exr and a PNG per channel when buffers (default: when render() was given buffers=); "
             "index.html (the inspector) when inspect. Raises obscura.Error naming the file on failure.")
        .def("__repr__", [](const FrameHolder& h) {
            const Frame& f = *h.frame;
            return "<obscura.Frame " + f.scene.name + " " + std::to_string(f.settings.width) + "x" +
                   std::to_string(f.settings.height) + ", " + pipeline_name(f.settings.pipeline) + ", ao " +
                   ao_method_name(f.settings.ao.method) + ">";
        });
}
}  // namespace obscura::python
