// buffers.exr and the per-channel PNG previews, both driven by the channel table.
#include <algorithm>
#include <cmath>

#include "core/encoding.h"
#include "core/image_io.h"
#include "core/random.h"
#include "gbuffer/gbuffer.h"

namespace obscura {
namespace {
uint8_t to8(float v) { return uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }
float srgb_encode_clamped(float c) { return srgb_encode(std::clamp(c, 0.0f, 1.0f)); }
// Range of a plane over the covered pixels (min, max); {0, 1} when nothing is covered.
void covered_range(const GBuffer& gb, const Plane<float>& p, float& lo, float& hi) {
    lo = INFINITY;
    hi = -INFINITY;
    for (size_t i = 0; i < p.data.size(); ++i)
        if (gb.covered(i)) {
            lo = std::min(lo, p.data[i]);
            hi = std::max(hi, p.data[i]);
        }
    if (!(lo <= hi)) lo = 0.0f, hi = 1.0f;
}
}  // namespace

void write_gbuffer_exr(const std::string& path, const GBuffer& gb, const std::vector<ExtraPlane>& extra) {
    // Compact: what the shading sees (the decoded floats), under the usual names.
    if (gb.compact()) return write_gbuffer_exr(path, decoded_gbuffer(gb), extra);
    std::vector<ExrChannel> channels;
    for (const ChannelInfo& info : gbuffer_channels()) {
        if (!gb.allocated.has(info.channel)) continue;
        for (size_t k = 0; k < info.exr_names.size(); ++k) {
            if (const Plane<uint32_t>* u = gb.uint_plane(info.channel))
                channels.push_back({info.exr_names[k], ExrType::Uint, u->data.data()});
            else
                channels.push_back({info.exr_names[k], ExrType::Float, gb.float_plane(info.channel, int(k))->data.data()});
        }
    }
    for (const ExtraPlane& e : extra) channels.push_back({e.exr_name, ExrType::Float, e.plane->data.data()});
    write_exr(path, gb.width, gb.height, channels, {{"obscura:background_Z", std::to_string(gb.background_depth)}});
}

void write_gbuffer_pngs(const std::string& dir, const GBuffer& gb, const std::vector<ExtraPlane>& extra) {
    if (gb.compact()) return write_gbuffer_pngs(dir, decoded_gbuffer(gb), extra);
    const size_t n = size_t(gb.width) * gb.height;
    std::vector<uint8_t> rgb(n * 3);
    auto save = [&](const std::string& name) { write_png(dir + "/" + name + ".png", gb.width, gb.height, 3, rgb); };
    for (const ChannelInfo& info : gbuffer_channels()) {
        Channel c = info.channel;
        if (!gb.allocated.has(c)) continue;
        std::fill(rgb.begin(), rgb.end(), uint8_t(0));
        if (c == Channel::Depth) {
            float lo, hi;
            covered_range(gb, gb.depth, lo, hi);
            for (size_t i = 0; i < n; ++i) {
                if (!gb.covered(i)) { rgb[3 * i] = 255; continue; }
                uint8_t g = to8(hi > lo ? (gb.depth.data[i] - lo) / (hi - lo) : 0.0f);
                rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
            }
        } else if (c == Channel::Position) {
            for (int k = 0; k < 3; ++k) {
                float lo, hi;
                covered_range(gb, gb.position[k], lo, hi);
                for (size_t i = 0; i < n; ++i)
                    if (gb.covered(i)) rgb[3 * i + k] = to8(hi > lo ? (gb.position[k].data[i] - lo) / (hi - lo) : 0.5f);
            }
        } else if (c == Channel::Normal) {
            for (size_t i = 0; i < n; ++i)
                if (gb.covered(i))
                    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = to8(gb.normal[k].data[i] * 0.5f + 0.5f);
        } else if (c == Channel::Albedo || c == Channel::Specular) {
            const Plane<float>* p = c == Channel::Albedo ? gb.albedo : gb.specular;
            for (size_t i = 0; i < n; ++i)
                for (int k = 0; k < 3; ++k) rgb[3 * i + k] = to8(srgb_encode_clamped(p[k].data[i]));
        } else if (c == Channel::Shininess) {
            for (size_t i = 0; i < n; ++i) {
                float s = gb.shininess.data[i];
                uint8_t g = to8(s > 1.0f ? std::log2(s) / std::log2(10000.0f) : 0.0f);
                rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = g;
            }
        } else if (c == Channel::Id) {
            for (size_t i = 0; i < n; ++i) {
                if (gb.id.data[i] == kNoGeometry) continue;
                uint32_t h = pcg_hash(gb.id.data[i]);
                rgb[3 * i] = uint8_t(64 + (h & 0xbf));
                rgb[3 * i + 1] = uint8_t(64 + ((h >> 8) & 0xbf));
                rgb[3 * i + 2] = uint8_t(64 + ((h >> 16) & 0xbf));
            }
        } else if (c == Channel::GeometricNormal) {
            for (size_t i = 0; i < n; ++i)
                if (gb.covered(i))
                    for (int k = 0; k < 3; ++k) rgb[3 * i + k] = to8(gb.geometric_normal[k].data[i] * 0.5f + 0.5f);
        } else if (c == Channel::Uv) {
            for (size_t i = 0; i < n; ++i)
                if (gb.covered(i))
                    for (int k = 0; k < 2; ++k) rgb[3 * i + k] = to8(gb.uv[k].data[i] - std::floor(gb.uv[k].data[i]));
        } else if (c == Channel::Emission) {
            for (size_t i = 0; i < n; ++i)
                for (int k = 0; k < 3; ++k) rgb[3 * i + k] = to8(srgb_encode_clamped(gb.emission[k].data[i]));
        } else if (c == Channel::Occlusion) {
            for (size_t i = 0; i < n; ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = to8(gb.occlusion.data[i]);
        } else if (c == Channel::Overdraw) {
            uint32_t hi = 1;
            for (uint32_t v : gb.overdraw.data) hi = std::max(hi, v);
            for (size_t i = 0; i < n; ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = to8(float(gb.overdraw.data[i]) / float(hi));
        }
        save(info.name);
    }
    for (const ExtraPlane& e : extra) {  // extra planes (AO and friends) are in [0, 1]: grey
        for (size_t i = 0; i < n; ++i) rgb[3 * i] = rgb[3 * i + 1] = rgb[3 * i + 2] = to8(e.plane->data[i]);
        save(e.exr_name);
    }
}
}  // namespace obscura
