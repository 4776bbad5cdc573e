#pragma once
// Shared pieces of the obscura Python module (module.cpp, frame_binding.cpp, ao_binding.cpp).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "frame/frame.h"
#include "scene/scene.h"

namespace obscura::python {
namespace py = pybind11;

// A rendered frame as Python holds it. The Frame refers to its Scene, so the holder keeps the
// scene alive; the NumPy arrays of Frame.buffers point into the frame's planes and hold the
// Python Frame object as their base, so the frame lives as long as any of its arrays.
struct FrameHolder {
    std::shared_ptr<const Scene> scene;
    std::unique_ptr<Frame> frame;
    nlohmann::json stats;  // stats.json, built once after the render
    int threads = 0;
    bool buffers_requested = false;  // buffers=[...] was given: write() writes buffers.exr
};

// The view as an estimator sees it (Frame.view, and the third argument of a custom estimator).
struct ViewInfo {
    View view;
    float ao_radius = 0.f;
};

// One plane of buffers.exr: its EXR channel name and the float or uint32 plane behind it.
struct BufferPlane {
    std::string exr_name;
    const Plane<float>* f = nullptr;
    const Plane<uint32_t>* u = nullptr;
};
// Every plane buffers.exr would hold for this frame, in its order (the G-buffer channel table,
// then Frame::extra_planes), so new channels appear here without a change to the module.
std::vector<BufferPlane> buffer_planes(const Frame& frame);

// A read-only (h, w) array over the plane's memory, kept alive by `owner`.
template <class T>
py::array plane_array(const Plane<T>& p, py::handle owner) {
    py::array_t<T> a({py::ssize_t(p.height), py::ssize_t(p.width)},
                     {py::ssize_t(p.width * sizeof(T)), py::ssize_t(sizeof(T))}, p.data.data(), owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}
// A float32 (h, w) copy of an array-like, for planes the caller hands in; ValueError naming `what`
// when it is not two-dimensional.
Plane<float> plane_from_array(const py::handle& a, const char* what);

// Python's shortest repr of a float: the text the command line would have been given, so that
// parse_float turns it into the same float as the flag would.
std::string float_text(double v);
// nlohmann::json -> Python objects (through the json module, so numbers keep their type).
py::object to_python(const nlohmann::json& j);

// Defined in frame_binding.cpp and ao_binding.cpp.
void bind_frame(py::module_& m);
void bind_ao(py::module_& m);
}  // namespace obscura::python
