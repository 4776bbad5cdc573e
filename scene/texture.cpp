// Textures: the box-filtered mip chain and the sampler's lookup (glTF 2.0 section 3.8.4, which
// takes its wrap modes and filters from OpenGL: OpenGL 4.6 core, sections 8.14.2 and 8.14.3).
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "core/error.h"
#include "scene/scene.h"
#include "scene/texture_limits.h"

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

vec2 UvTransform::apply_linear(vec2 d) const {
    const float c = std::cos(rotation), s = std::sin(rotation);
    const vec2 scaled = d * scale;
    return vec2(c * scaled.x + s * scaled.y, -s * scaled.x + c * scaled.y);
}
vec2 UvTransform::apply(vec2 uv) const { return offset + apply_linear(uv); }

namespace {
// Texel index i (any integer, as a double so that huge coordinates cannot overflow) wrapped into
// [0, n): REPEAT takes i mod n, MIRRORED_REPEAT mirrors every other period (period 2n),
// CLAMP_TO_EDGE clamps to the edge texels (OpenGL 4.6 section 8.14.2, table 8.20).
int wrap_index(double i, int n, Wrap mode) {
    if (mode == Wrap::ClampToEdge) return int(std::clamp(i, 0.0, double(n - 1)));
    if (mode == Wrap::MirroredRepeat) {
        double m = std::fmod(i, 2.0 * n);
        if (m < 0) m += 2.0 * n;
        int k = std::min(int(m), 2 * n - 1);
        return k < n ? k : 2 * n - 1 - k;
    }
    double m = std::fmod(i, double(n));
    int k = int(m < 0 ? m + n : m);
    return k >= n ? 0 : k;
}

const vec4& at(const Texture::Level& l, double x, double y, const Sampler& s) {
    return l.texels[size_t(wrap_index(y, l.height, s.wrap_t)) * size_t(l.width) + size_t(wrap_index(x, l.width, s.wrap_s))];
}

// NEAREST: the texel whose square holds uv (i = floor(u w)).
vec4 nearest(const Texture::Level& l, vec2 uv, const Sampler& s) {
    return at(l, std::floor(double(uv.x) * l.width), std::floor(double(uv.y) * l.height), s);
}

// The bilinear weights' sub-texel precision: 8 bits, as GPUs filter (Direct3D 11 section
// 7.18.16.1; Vulkan's subTexelPrecisionBits). Interpolated float uvs are a few 1e-6 texels off
// for a 64-texel texture (up to ~1e-3 at 4096), so exact weights would blend a pixel that sits on
// a texel centre with its neighbours by that much; 1/256 texel absorbs it, at an error of at most
// 1/512 of the difference between neighbouring texels elsewhere.
constexpr float kSubTexelSteps = 256.0f;
float quantised_weight(float t) { return std::nearbyint(t * kSubTexelSteps) / kSubTexelSteps; }

// LINEAR: the four texels around uv, texel centres at half-integers.
vec4 bilinear(const Texture::Level& l, vec2 uv, const Sampler& s) {
    float fx = uv.x * float(l.width) - 0.5f, fy = uv.y * float(l.height) - 0.5f;
    float x0f = std::floor(fx), y0f = std::floor(fy);
    float tx = quantised_weight(fx - x0f), ty = quantised_weight(fy - y0f);
    const double x0 = x0f, y0 = y0f;
    vec4 top = at(l, x0, y0, s) * (1.0f - tx) + at(l, x0 + 1.0, y0, s) * tx;
    vec4 bottom = at(l, x0, y0 + 1.0, s) * (1.0f - tx) + at(l, x0 + 1.0, y0 + 1.0, s) * tx;
    return top * (1.0f - ty) + bottom * ty;
}

vec4 filter_level(const Texture::Level& l, vec2 uv, const Sampler& s, bool linear) {
    return linear ? bilinear(l, uv, s) : nearest(l, uv, s);
}
}  // namespace

vec4 Texture::texel(int level, long long x, long long y, const Sampler& s) const {
    const Level& l = levels[size_t(std::clamp(level, 0, int(levels.size()) - 1))];
    return at(l, double(x), double(y), s);
}

vec4 Texture::sample(vec2 uv, float lod, const Sampler& sampler) const {
    if (levels.empty()) return vec4(1.0f);
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) uv = vec2(0.0f);
    if (std::isnan(lod)) lod = 0.0f;
    const int last = int(levels.size()) - 1;
    // lod <= 0: magnification (OpenGL's switch-over constant c = 0).
    if (!(lod > 0.0f)) return filter_level(levels[0], uv, sampler, sampler.mag_linear);
    lod = std::min(lod, float(last));
    const MinFilter f = sampler.min;
    const bool linear_texels = f == MinFilter::Linear || f == MinFilter::LinearMipmapNearest || f == MinFilter::LinearMipmapLinear;
    if (f == MinFilter::Nearest || f == MinFilter::Linear) return filter_level(levels[0], uv, sampler, linear_texels);
    if (f == MinFilter::NearestMipmapNearest || f == MinFilter::LinearMipmapNearest) {
        // The nearest level: d = ceil(lod + 1/2) - 1 (OpenGL 4.6 equation 8.10).
        int d = std::clamp(int(std::ceil(lod + 0.5f)) - 1, 0, last);
        return filter_level(levels[size_t(d)], uv, sampler, linear_texels);
    }
    // *_MIPMAP_LINEAR: the two levels around lod, blended by its fraction.
    int l0 = int(lod);
    int l1 = std::min(l0 + 1, last);
    float t = lod - float(l0);
    vec4 a = filter_level(levels[size_t(l0)], uv, sampler, linear_texels);
    if (t <= 0.0f || l1 == l0) return a;
    return a * (1.0f - t) + filter_level(levels[size_t(l1)], uv, sampler, linear_texels) * t;
}

namespace {
uint32_t read_u32be(const uint8_t* p) { return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]; }
uint32_t read_u16be(const uint8_t* p) { return uint32_t(p[0]) << 8 | p[1]; }

// PNG (ISO/IEC 15948 section 11.2.2): the signature, then IHDR first, width and height big-endian.
std::optional<ImageSize> png_size(const uint8_t* b, size_t size) {
    static const uint8_t signature[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    if (size < 8 + 8 + 8 || std::memcmp(b, signature, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) return std::nullopt;
    return ImageSize{read_u32be(b + 16), read_u32be(b + 20)};
}

// JPEG (ITU T.81 annex B): marker segments after SOI up to the first frame header (SOFn), whose
// payload is precision, height, width. Bytes between segments are skipped as stb_image skips them.
std::optional<ImageSize> jpeg_size(const uint8_t* b, size_t size) {
    if (size < 3 || b[0] != 0xFF || b[1] != 0xD8) return std::nullopt;
    size_t i = 2;
    while (i + 1 < size) {
        if (b[i] != 0xFF) { ++i; continue; }
        while (i < size && b[i] == 0xFF) ++i;  // fill bytes
        if (i >= size) break;
        const uint8_t marker = b[i++];
        if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no payload
        if (marker == 0xD9 || i + 2 > size) break;
        const size_t length = read_u16be(b + i);
        const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (frame) {
            if (length < 7 || i + 7 > size) break;
            return ImageSize{read_u16be(b + i + 5), read_u16be(b + i + 3)};
        }
        if (length < 2) break;
        i += length;
    }
    return std::nullopt;
}

std::string mebibytes(uint64_t bytes) { return std::to_string((bytes + (uint64_t(1) << 20) - 1) >> 20) + " MiB"; }
}  // namespace

std::optional<ImageSize> declared_image_size(const uint8_t* bytes, size_t size) {
    if (auto png = png_size(bytes, size)) return png;
    return jpeg_size(bytes, size);
}

uint64_t texture_bytes(uint32_t width, uint32_t height) {
    // make_texture's chain: each level halves each side (rounding down, at least 1) down to 1x1.
    uint64_t texels = 0, w = std::max<uint32_t>(width, 1), h = std::max<uint32_t>(height, 1);
    while (true) {
        texels += w * h;
        if (w == 1 && h == 1) break;
        w = std::max<uint64_t>(1, w / 2);
        h = std::max<uint64_t>(1, h / 2);
    }
    return texels * sizeof(vec4);
}

uint64_t scene_texture_limit() {
    const char* text = std::getenv("OBSCURA_TEXTURE_LIMIT");
    if (!text || !*text) return kMaxSceneTextureBytes;
    char* end = nullptr;
    errno = 0;
    const unsigned long long bytes = std::strtoull(text, &end, 10);
    if (errno != 0 || *end != '\0' || bytes == 0 || !std::isdigit((unsigned char)text[0]))
        throw Error(std::string("OBSCURA_TEXTURE_LIMIT: '") + text + "' is not a positive number of bytes");
    return bytes;
}

std::string reserve_texture_bytes(const std::string& image, uint32_t width, uint32_t height, uint64_t limit, uint64_t& used) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    if (width > kMaxTextureSide || height > kMaxTextureSide)
        return image + " declares " + size + " texels, more than the " + std::to_string(kMaxTextureSide) + " per side an image may have";
    const uint64_t bytes = texture_bytes(width, height);
    if (used + bytes > limit) {
        const std::string total = used == 0 ? "" : ", with the scene's other textures " + mebibytes(used + bytes);
        return image + " declares " + size + " texels, whose mip chain takes " + mebibytes(bytes) + total + ": more than the " +
               mebibytes(limit) + " a scene's textures may take";
    }
    used += bytes;
    return "";
}
}  // namespace obscura
