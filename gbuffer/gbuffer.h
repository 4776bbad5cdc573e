#pragma once
// The G-buffer: one contiguous plane per channel (structure of arrays). The table of channels
// drives allocation, buffers.exr, the PNG previews, the --buffers help text and the docs.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include "core/parallel.h"
#include "core/plane.h"
#include "gbuffer/compact.h"
#include "rasterizer/view.h"

namespace obscura {
struct Scene;
struct VisibilityBuffer;

// Id of a pixel no triangle covers.
constexpr uint32_t kNoGeometry = 0xffffffffu;

// Ng, uv, emission and occlusion come last so that the older channels keep their order in
// buffers.exr; a frame allocates them only when the scene has what they hold (frame_rules()).
enum class Channel : int { Depth, Position, Normal, Albedo, Specular, Shininess, Id, Overdraw, GeometricNormal, Uv, Emission, Occlusion, Count };

struct ChannelInfo {
    Channel channel;
    const char* name;                    // --buffers name
    std::vector<const char*> exr_names;  // channel names in buffers.exr
    const char* type;                    // "float" or "uint32"
    const char* description;
    const char* background;              // value where no triangle covers the pixel
    const char* png_mapping;             // how the PNG preview maps values to colour
};
const std::vector<ChannelInfo>& gbuffer_channels();
const ChannelInfo& channel_info(Channel c);
int components(Channel c);

// The set of channels a frame allocates (bit per Channel).
struct ChannelSet {
    uint32_t bits = 0;
    bool has(Channel c) const { return bits & (1u << int(c)); }
    void add(Channel c) { bits |= 1u << int(c); }
    static ChannelSet all() { return {(1u << int(Channel::Count)) - 1u}; }
    static ChannelSet of(std::initializer_list<Channel> channels) {
        ChannelSet s;
        for (Channel c : channels) s.add(c);
        return s;
    }
};

struct GBuffer {
    int width = 0, height = 0;
    ChannelSet allocated;
    Plane<float> depth;            // Z: view-space depth (distance along the view axis); background = View::zfar
    Plane<float> position[3];      // P.X P.Y P.Z: world position; background 0
    Plane<float> normal[3];        // N.X N.Y N.Z: world shading normal, unit, facing the viewer; background 0
    Plane<float> albedo[3];        // k_d, linear; background 0
    Plane<float> specular[3];      // k_s, linear; background 0
    Plane<float> shininess;        // Blinn-Phong alpha; background 0
    Plane<uint32_t> id;            // material id in the low 16 bits, object id in the high 16; kNoGeometry
    Plane<uint32_t> overdraw;      // fragments rasterized at the pixel before the depth test
    Plane<float> geometric_normal[3];  // Ng.X Ng.Y Ng.Z: the interpolated normal before the normal map; background 0
    Plane<float> uv[2];            // uv.U uv.V: TEXCOORD_0; background 0
    Plane<float> emission[3];      // emitted radiance, linear; background 0
    Plane<float> occlusion;        // baked ambient occlusion (1 = open); background 1
    // --gbuffer-format compact (gbuffer/compact.h): N, albedo, specular and shininess live in these
    // instead of the float planes above (specular and shininess share one word per pixel). The
    // float planes then hold only what a consumer decoded into them (the lease of a pass that
    // reads float planes, frame_internal.h), never what the resolve wrote.
    GBufferFormat format = GBufferFormat::Full;
    Plane<uint32_t> normal_oct;      // N.oct: octahedral snorm16 x2; background compact::kOctZero
    Plane<uint32_t> albedo_srgb8;    // albedo.srgb8: 8-bit sRGB R, G, B; background 0
    Plane<uint32_t> specular_srgb8;  // specular.srgb8: 8-bit sRGB R, G, B, shininess code; background 0
    bool compact() const { return format == GBufferFormat::Compact; }
    // Whether channel c is stored in a compact plane in this G-buffer.
    bool stored_compact(Channel c) const {
        return compact() && (c == Channel::Normal || c == Channel::Albedo || c == Channel::Specular || c == Channel::Shininess);
    }
    // The compact plane of channel c (null when c is not stored compact).
    Plane<uint32_t>* compact_plane(Channel c);

    void allocate(int w, int h, ChannelSet channels);  // depth is always allocated
    // One channel at width x height, background-filled when its size changes; fill = false only
    // sizes it (the content is then unspecified), for a writer of every pixel: resolve_gbuffer.
    void allocate_channel(Channel c, bool fill = true);
    bool covered(size_t i) const { return depth.data[i] < background_depth; }
    float background_depth = 1e30f;
    size_t bytes() const;
    // Component k of a float channel (Z, P, N, albedo, specular, shininess, Ng, uv, emission,
    // occlusion), or null for the
    // uint32 channels; uint_plane is the reverse. Every exporter goes through these two.
    const Plane<float>* float_plane(Channel c, int k) const;
    const Plane<uint32_t>* uint_plane(Channel c) const;
};

// Resolves the rasterizer's visibility buffer into the channels of `fill` (which must be
// allocated): interpolates the visible triangle's attributes, samples textures, maps materials.
// Tile-parallel, deterministic. Each channel is a pure function of the visibility buffer, so the
// frame graph may resolve channels in separate passes and cull the ones nobody reads.
void resolve_gbuffer(const Scene& scene, const View& view, const VisibilityBuffer& vis, ChannelSet fill, GBuffer& gb);

// resolve_gbuffer tile by tile, for the rasterizer's fused tile loop (rasterize_tiles_fused): the
// per-frame state (channels, per-material constants) made once, then each tile resolved from a
// tile-local visibility buffer while it is in cache. Every pixel is the same pure function of its
// visibility record as in resolve_gbuffer, so the planes are the same bits. The overdraw channel
// is not a resolve (the rasterizer's counts) and is refused.
// `staging`: per-thread one-row G-buffers, kept by the caller from frame to frame. `stream`: write
// the planes with non-temporal stores (for frames whose planes are far larger than the caches,
// which a later pass reads from memory anyway).
namespace gbuffer_detail { struct Resolve; }
using TileGBuffers = tbb::enumerable_thread_specific<GBuffer>;
class TileResolver {
public:
    TileResolver(const Scene& scene, const View& view, ChannelSet fill, GBuffer& gb, TileGBuffers& staging, bool stream);
    ~TileResolver();
    TileResolver(const TileResolver&) = delete;
    TileResolver& operator=(const TileResolver&) = delete;
    // The pixels of rect (a tile of the screen's TileGrid) from `tile`, which holds them (its origin
    // may be the rect's corner). Tiles are independent: call from any thread, one task per tile.
    void resolve(const VisibilityBuffer& tile, const TileRect& rect) const;

private:
    std::unique_ptr<gbuffer_detail::Resolve> r_;  // the channels and per-material constants, into gb_
    GBuffer& gb_;
    TileGBuffers& staging_;
    bool stream_;
    ChannelSet live_;
    struct TileThread {  // per worker thread: the resolve into its staging row, and the planes to copy
        std::unique_ptr<gbuffer_detail::Resolve> r;
        std::vector<std::pair<uint32_t*, const uint32_t*>> planes;
        ~TileThread();
    };
    std::unique_ptr<tbb::enumerable_thread_specific<TileThread>> per_thread_;
};

// buffers.exr (every allocated channel plus `extra` planes such as AO) and one PNG per channel.
struct ExtraPlane { std::string exr_name; const Plane<float>* plane; };
// Bytes per pixel channel c takes in format f (0 for shininess in compact: it shares specular's word).
size_t channel_bytes_per_pixel(Channel c, GBufferFormat f);
// A copy of gb in the full format: compact channels decoded to the float planes the shading sees
// (what buffers.exr, the PNGs and the Python module show in compact mode).
GBuffer decoded_gbuffer(const GBuffer& gb);
// Decodes channel c's compact plane into out's float planes for c (out may be gb itself).
void decode_channel(const GBuffer& gb, Channel c, GBuffer& out);

void write_gbuffer_exr(const std::string& path, const GBuffer& gb, const std::vector<ExtraPlane>& extra);
void write_gbuffer_pngs(const std::string& dir, const GBuffer& gb, const std::vector<ExtraPlane>& extra);
}  // namespace obscura

namespace obscura {
struct RasterOptions;
// Per-triangle material state the rasterizer needs (double-sided, alpha-masked) and the alpha
// test itself; keeps materials out of the rasterizer. Holds the storage the options point to.
struct SurfaceRaster {
    std::vector<uint8_t> double_sided, masked;
    bool any_masked = false;
};
SurfaceRaster surface_raster_state(const Scene& scene);
void apply_surface_raster_state(const Scene& scene, const SurfaceRaster& state, RasterOptions& options);
}  // namespace obscura
