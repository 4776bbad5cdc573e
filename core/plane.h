#pragma once
// A Plane is one channel of a screen-sized buffer: a contiguous row-major array, cache-line
// aligned, so that passes are plain loops over arrays (structure of arrays, not of pixels).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>
#include <tbb/cache_aligned_allocator.h>

namespace obscura {
template <class T>
struct Plane {
    int width = 0, height = 0;
    std::vector<T, tbb::cache_aligned_allocator<T>> data;

    Plane() = default;
    Plane(int w, int h, T fill = T{}) : width(w), height(h), data(size_t(w) * size_t(h), fill) {}
    bool empty() const { return data.empty(); }
    T& at(int x, int y) { return data[size_t(y) * size_t(width) + size_t(x)]; }
    const T& at(int x, int y) const { return data[size_t(y) * size_t(width) + size_t(x)]; }
    T* row(int y) { return data.data() + size_t(y) * size_t(width); }
    const T* row(int y) const { return data.data() + size_t(y) * size_t(width); }
    size_t bytes() const { return data.size() * sizeof(T); }

    // Makes the plane w x h, keeping its storage when it already has that size (frame after frame,
    // so a warm frame neither allocates nor page-faults). The content is then whatever the last
    // writer left: a pass that calls this must write every pixel it owns, or fill() first.
    void resize(int w, int h) {
        if (width == w && height == h && data.size() == size_t(w) * size_t(h)) return;
        width = w;
        height = h;
        data.assign(size_t(w) * size_t(h), T{});
    }
    // resize(), then every pixel set to v.
    void resize(int w, int h, T v) {
        if (width == w && height == h && data.size() == size_t(w) * size_t(h)) {
            std::fill(data.begin(), data.end(), v);
            return;
        }
        width = w;
        height = h;
        data.assign(size_t(w) * size_t(h), v);
    }
};
}  // namespace obscura
