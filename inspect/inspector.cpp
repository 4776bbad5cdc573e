// The inspector page: gathers the frame's planes and reports into JSON and embeds them in page.html.
#include "inspect/inspector.h"

#include <tbb/parallel_for.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <string_view>

#include "core/encoding.h"
#include "core/error.h"
#include "core/file_io.h"
#include "frame/frame.h"
#include "frame/planes.h"

namespace obscura {
extern const char* const kInspectorPage;  // page.cpp, generated from page.html

namespace {
// One plane as the page carries it: 32-bit words (float bits or uint32) in row-major order.
struct Source {
    std::string name;
    bool is_uint = false;
    const void* data = nullptr;
};

// How the page shows a group by default (see page.html: defaultState()).
std::string kind_of(const std::string& name) {
    const PlaneInfo* plane = find_plane(name);
    return plane ? plane->kind : "scalar";
}

// Every stride-th pixel in x and y; each word minus the previous one (mod 2^32, row-major), bytes
// split into four planes (all low bytes, ..., all high bytes), then zlib. Smooth data (depth,
// positions, flat colours) turns into long runs of small deltas, which deflate well. Lossless.
std::string encode(const Source& s, int w, int h, int stride, int level) {
    const int cw = (w + stride - 1) / stride, ch = (h + stride - 1) / stride;
    const size_t n = size_t(cw) * size_t(ch);
    std::vector<uint8_t> shuffled(4 * n);
    const auto* words = static_cast<const uint32_t*>(s.data);
    uint32_t prev = 0;
    size_t i = 0;
    for (int y = 0; y < h; y += stride)
        for (int x = 0; x < w; x += stride, ++i) {
            uint32_t v;
            std::memcpy(&v, words + size_t(y) * size_t(w) + size_t(x), 4);
            uint32_t d = v - prev;
            prev = v;
            for (int b = 0; b < 4; ++b) shuffled[size_t(b) * n + i] = uint8_t(d >> (8 * b));
        }
    uLongf size = compressBound(uLong(shuffled.size()));
    std::vector<uint8_t> packed(size);
    if (compress2(packed.data(), &size, shuffled.data(), uLong(shuffled.size()), level) != Z_OK)
        throw Error("inspector: zlib could not compress plane " + s.name);
    packed.resize(size);
    return base64_encode(packed);
}
}  // namespace

nlohmann::json inspector_data(const Frame& frame, const nlohmann::json& stats, const InspectorOptions& options) {
    const int w = frame.settings.width, h = frame.settings.height;
    const GBuffer& gb = frame.gb;

    // Every live plane by its EXR name, then the groups of buffer_names() whose planes are all here.
    std::vector<Source> sources = {{"beauty.R", false, frame.beauty[0].data.data()},
                                   {"beauty.G", false, frame.beauty[1].data.data()},
                                   {"beauty.B", false, frame.beauty[2].data.data()}};
    nlohmann::json groups = nlohmann::json::array();
    groups.push_back({{"name", "beauty"},
                      {"kind", "color"},
                      {"type", "float"},
                      {"components", {"beauty.R", "beauty.G", "beauty.B"}},
                      {"description", "shaded linear radiance (beauty.exr); shown through beauty.png's ACES tonemap"}});
    for (const ChannelInfo& info : gbuffer_channels()) {
        if (!gb.allocated.has(info.channel)) continue;
        if (gb.stored_compact(info.channel) && gb.float_plane(info.channel, 0)->empty()) continue;  // not decoded (Frame::render)
        const bool is_uint = std::string(info.type) == "uint32";
        nlohmann::json comps = nlohmann::json::array();
        for (size_t k = 0; k < info.exr_names.size(); ++k) {
            const void* data = is_uint ? static_cast<const void*>(gb.uint_plane(info.channel)->data.data())
                                       : static_cast<const void*>(gb.float_plane(info.channel, int(k))->data.data());
            sources.push_back({info.exr_names[k], is_uint, data});
            comps.push_back(info.exr_names[k]);
        }
        groups.push_back({{"name", info.name}, {"kind", kind_of(info.name)}, {"type", info.type}, {"components", comps},
                          {"description", info.description}, {"background", info.background}});
    }
    std::vector<ExtraPlane> extra = frame.extra_planes();
    for (const BufferInfo& b : buffer_names()) {
        bool all = !b.exr_names.empty();
        for (const std::string& e : b.exr_names)
            all = all && std::any_of(extra.begin(), extra.end(), [&](const ExtraPlane& x) { return x.exr_name == e; });
        if (!all) continue;
        for (const std::string& e : b.exr_names)
            for (const ExtraPlane& x : extra)
                if (x.exr_name == e) sources.push_back({e, false, x.plane->data.data()});
        groups.push_back({{"name", b.name}, {"kind", kind_of(b.name)}, {"type", "float"}, {"components", b.exr_names},
                          {"description", b.description}, {"background", "0"}});
    }

    // Encode all planes at stride 1; if they exceed the budget, at the stride that should fit
    // (sizes scale with the pixel count), and step on until they do. Frames over 4 Mpixel are
    // first probed at a stride carrying ~1 Mpixel, so that a huge frame is never encoded whole:
    // its full size is then an estimate (probe size x stride^2), and one stride finer is tried.
    std::vector<std::string> encoded(sources.size());
    auto encode_all = [&](int stride) {
        tbb::parallel_for(size_t(0), sources.size(), [&](size_t i) { encoded[i] = encode(sources[i], w, h, stride, options.zlib_level); });
        uint64_t total = 0;
        for (const std::string& e : encoded) total += e.size();
        return total;
    };
    const uint64_t pixels = uint64_t(w) * uint64_t(h);
    int stride = 1;
    uint64_t full = 0, payload = 0;
    bool estimated = false;
    if (pixels > options.probe_above_pixels) {
        int probe = int(std::ceil(std::sqrt(double(pixels) / double(std::min<uint64_t>(options.probe_above_pixels / 4 + 1, 1u << 20)))));
        full = encode_all(probe) * uint64_t(probe) * uint64_t(probe);
        estimated = true;
        stride = std::max(1, int(std::ceil(std::sqrt(double(full) / double(options.budget_bytes)))));
        if (stride > 1) {
            uint64_t finer = encode_all(stride - 1);
            if (finer <= options.budget_bytes) stride -= 1, payload = finer;
        }
        if (payload == 0) payload = encode_all(stride);
        if (stride == 1) full = payload, estimated = false;
    } else {
        full = payload = encode_all(1);
    }
    while (payload > options.budget_bytes && stride < std::max(w, h)) {
        int guess = int(std::ceil(stride * std::sqrt(double(payload) / double(options.budget_bytes))));
        stride = std::max(stride + 1, guess);
        payload = encode_all(stride);
    }
    const int cw = (w + stride - 1) / stride, ch = (h + stride - 1) / stride;

    nlohmann::json planes = nlohmann::json::array();
    for (size_t i = 0; i < sources.size(); ++i)
        planes.push_back({{"name", sources[i].name},
                          {"type", sources[i].is_uint ? "uint32" : "float"},
                          {"encoding", "delta-u32 byteshuffle zlib base64"},
                          {"data", std::move(encoded[i])}});

    nlohmann::json passes = nlohmann::json::array();
    for (const PassReport& r : frame.graph.pass_reports())
        passes.push_back({{"name", r.name}, {"live", r.live}, {"reason", r.reason}, {"reads", r.reads}, {"writes", r.writes}});
    nlohmann::json resources = nlohmann::json::array();
    for (const ResourceReport& r : frame.graph.resource_reports())
        resources.push_back({{"name", r.name},
                             {"type", r.type},
                             {"bytes_per_pixel", r.bytes_per_pixel},
                             {"bytes", uint64_t(r.bytes_per_pixel) * uint64_t(w) * uint64_t(h)},
                             {"live", r.live},
                             {"imported", r.imported},
                             {"target", r.target},
                             {"description", r.description}});

    std::string notice;
    if (stride > 1)
        notice = "This page carries every " + std::to_string(stride) + (stride == 2 ? "nd" : stride == 3 ? "rd" : "th") +
                 " pixel in x and y (" + std::to_string(cw) + "x" + std::to_string(ch) + " of " + std::to_string(w) + "x" +
                 std::to_string(h) + "): the full-resolution planes would take " + std::string(estimated ? "about " : "") + std::to_string(full >> 20) +
                 " MiB, over the page budget of " + std::to_string(options.budget_bytes >> 20) +
                 " MiB. Values are exact at the pixels carried; buffers.exr has them all.";
    return {{"format", "obscura-inspector-1"},
            {"scene", frame.scene.name},
            {"width", w},
            {"height", h},
            {"stride", stride},
            {"carried", {cw, ch}},
            {"budget_bytes", options.budget_bytes},
            {"payload_bytes", payload},
            {"full_payload_bytes", full},
            {"full_payload_estimated", estimated},
            {"notice", notice},
            {"background_Z", gb.background_depth},
            {"stats", stats},
            {"passes", passes},
            {"resources", resources},
            {"groups", groups},
            {"planes", planes}};
}

std::string inspector_html(const nlohmann::json& data) {
    // "</" would end the <script> element early; "<\/" is the same JSON string.
    const std::string json = data.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    const std::string_view page = kInspectorPage, marker = "/*OBSCURA_DATA*/";
    const size_t at = page.find(marker);
    if (at == std::string::npos) throw Error("inspector: page template has no data marker");
    std::string out;
    out.reserve(page.size() + json.size() + 64);
    out += page.substr(0, at);
    for (size_t from = 0;;) {
        size_t lt = json.find("</", from);
        out.append(json, from, lt == std::string::npos ? std::string::npos : lt - from);
        if (lt == std::string::npos) break;
        out += "<\\/";
        from = lt + 2;
    }
    out += page.substr(at + marker.size());
    return out;
}

std::vector<uint32_t> decode_plane(const std::string& data, size_t n) {
    std::vector<uint8_t> packed;
    if (!base64_decode(data, packed)) throw Error("inspector: plane data is not base64");
    std::vector<uint8_t> raw(4 * n);
    uLongf size = uLongf(raw.size());
    if (uncompress(raw.data(), &size, packed.data(), uLong(packed.size())) != Z_OK || size != raw.size())
        throw Error("inspector: plane data does not inflate to " + std::to_string(n) + " words");
    std::vector<uint32_t> out(n);
    uint32_t prev = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t d = uint32_t(raw[i]) | uint32_t(raw[n + i]) << 8 | uint32_t(raw[2 * n + i]) << 16 | uint32_t(raw[3 * n + i]) << 24;
        out[i] = prev += d;
    }
    return out;
}

void write_inspector(const std::string& dir, const Frame& frame, const nlohmann::json& stats, const InspectorOptions& options) {
    write_text_file(dir + "/index.html", inspector_html(inspector_data(frame, stats, options)));
}
}  // namespace obscura
