#include <algorithm>
#include <cmath>

#include "scene/scene.h"

namespace obscura {
Texture make_texture(int width, int height, std::vector<vec4> linear_rgba) {
    Texture t;
    t.levels.push_back({width, height, std::move(linear_rgba)});
    // Box-filtered mip chain down to 1x1; odd sizes take the last row/column twice.
    while (t.levels.back().width > 1 || t.levels.back().height > 1) {
        const Texture::Level& src = t.levels.back();
        Texture::Level dst;
        dst.width = std::max(1, src.width / 2);
        dst.height = std::max(1, src.height / 2);
        dst.texels.resize(size_t(dst.width) * dst.height);
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x) {
                int x0 = std::min(2 * x, src.width - 1), x1 = std::min(2 * x + 1, src.width - 1);
                int y0 = std::min(2 * y, src.height - 1), y1 = std::min(2 * y + 1, src.height - 1);
                auto at = [&](int xx, int yy) { return src.texels[size_t(yy) * src.width + xx]; };
                dst.texels[size_t(y) * dst.width + x] = 0.25f * (at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1));
            }
        t.levels.push_back(std::move(dst));
    }
    return t;
}

namespace {
vec4 bilinear(const Texture::Level& l, vec2 uv) {
    // Repeat wrapping; texel centres at half-integers.
    float fx = uv.x * float(l.width) - 0.5f, fy = uv.y * float(l.height) - 0.5f;
    float x0f = std::floor(fx), y0f = std::floor(fy);
    float tx = fx - x0f, ty = fy - y0f;
    auto wrap = [](float v, int n) {
        double m = std::fmod(double(v), double(n));
        int i = int(m < 0 ? m + n : m);
        return i >= n ? 0 : i;
    };
    int x0 = wrap(x0f, l.width), x1 = wrap(x0f + 1.0f, l.width);
    int y0 = wrap(y0f, l.height), y1 = wrap(y0f + 1.0f, l.height);
    auto at = [&](int x, int y) { return l.texels[size_t(y) * l.width + x]; };
    vec4 top = at(x0, y0) * (1.0f - tx) + at(x1, y0) * tx;
    vec4 bottom = at(x0, y1) * (1.0f - tx) + at(x1, y1) * tx;
    return top * (1.0f - ty) + bottom * ty;
}
}  // namespace

vec4 Texture::sample(vec2 uv, float lod) const {
    if (levels.empty()) return vec4(1.0f);
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = vec2(0.0f);
    if (!std::isfinite(lod)) lod = 0.0f;
    float max_level = float(levels.size() - 1);
    lod = std::clamp(lod, 0.0f, max_level);
    int l0 = int(lod);
    int l1 = std::min(l0 + 1, int(levels.size()) - 1);
    float t = lod - float(l0);
    vec4 a = bilinear(levels[size_t(l0)], uv);
    if (t <= 0.0f || l1 == l0) return a;
    return a * (1.0f - t) + bilinear(levels[size_t(l1)], uv) * t;
}
}  // namespace obscura
