#pragma once
// A frame of Obscura, declared as a frame graph (core/frame_graph.h): passes that read and write
// named resources (G-buffer channels, the AO planes, the beauty image). What the user asked to
// see is marked as a target; what the scene holds decides what shading reads (the rules are
// listed once, in frame_rules(), and in ARCHITECTURE.md); every pass and channel that no target
// depends on is culled and never runs or is allocated.
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/frame_graph.h"
#include "frame/ao_plan.h"
#include "gbuffer/gbuffer.h"
#include "rasterizer/rasterizer.h"
#include "shading/light_culling.h"
#include "shading/shading.h"
#include "ssao/ssao.h"

namespace obscura {
class RayScene;
struct ForwardInputs;
struct PlaneInfo;

// How the frame is shaded (--pipeline). All three call shade_blinn_phong with the same inputs.
enum class Pipeline : uint8_t {
    Forward,          // shade every fragment that passes the depth test when it is drawn (overdraw costs shading)
    ForwardZPrepass,  // depth pre-pass, then a second geometry pass shading exactly the visible fragments
    Deferred,         // G-buffer, then one shading pass over it
};
Pipeline parse_pipeline(const std::string& name);  // Error listing the valid names
const char* pipeline_name(Pipeline p);

// The largest image side a frame renders, supersampled size included: the command line's --size,
// the Python module's size= and --ssaa are all checked against it.
constexpr int kMaxImageSide = 16384;
// The frame's whole-number options (ssao/ao_settings.h has the AO ones); FrameSettings outside them is an Error.
inline constexpr IntRange kSsaaRange{"--ssaa", 1, 16};
inline constexpr IntRange kLightsRange{"--lights", 0, 65536};

struct FrameSettings {
    int width = 1280, height = 720;
    int camera = -1;  // index into Scene::cameras; -1: the scene's first camera, else one framing the bounds
    AoSettings ao;
    std::string ao_radius_source = "default";  // where ao.radius came from: "flag", "scene extras" or "default" (scene_effects.h)
    std::vector<std::string> buffers;  // targets besides the beauty image: names from buffer_names(), or "all"
    bool no_cull = false;              // run every pass and allocate every channel (--no-cull)
    std::optional<vec3> ambient;       // L_a; default: the scene's
    vec3 background{0.05f, 0.05f, 0.06f};  // linear radiance where no triangle covers the pixel
    bool default_light = true;         // a scene without lights gets one directional key light
    bool check_finite = false;         // after every pass, Error naming the pass and pixel of any NaN/Inf
    Pipeline pipeline = Pipeline::Deferred;
    LightCulling light_culling = LightCulling::None;
    int extra_lights = 0;              // --lights N: point lights placed in the scene bounds (add_scattered_lights)
    int ssaa = 1;                      // K: render K x K samples per pixel, box-filter resolve
    GBufferFormat gbuffer_format = GBufferFormat::Full;  // --gbuffer-format (gbuffer/compact.h)
    // Frame::vis holds the screen's visibility buffer after render() (tests, tools reading it). Off:
    // where no pass of the frame reads it either, the G-buffer resolve runs inside the
    // rasterizer's tile loop and no screen-sized visibility buffer is written (Frame::fused_resolve).
    bool keep_visibility = false;
};

// The payloads of the frame graph's resources (frame_planes()): a pass gets them only through its
// PassContext, so it can touch only what its setup declared.
// A G-buffer channel: which channel of which G-buffer (the frame's).
struct GBufferChannel {
    GBuffer* gb = nullptr;
    Channel channel = Channel::Depth;
};
// Planes outside the G-buffer (AO, SSDO's terms, direct light, beauty): `count` planes from `first`.
struct PlaneGroup {
    Plane<float>* first = nullptr;
    int count = 0;
    Plane<float>& operator[](int k) const { return first[k]; }
};

// The AO guard band (--ao-guard-band, AoSettings::guard_band): what `rasterize.band` writes and the
// screen-space AO pass reads: the visibility, Z and N (and, for ssdo, albedo and direct light)
// rasterised over the frame's view extended by `pixels` on every side (extend_view). The frame's
// own visibility buffer and G-buffer are made exactly as without it.
struct AoGuardBand {
    int pixels = 0;  // the band this render used (0: none; auto decides it from Z when it runs)
    View view;
    VisibilityBuffer vis;
    GBuffer gb;
    Plane<float> direct[3];
    // --ao-layers 2: the second layer over the extended view too (its Z is what the AO pass reads).
    SecondLayer second;
    VisibilityBuffer vis2;
    GBuffer gb2;
};

// --ao hybrid: what ao.trace writes and ao.merge reads, the ray-traced O (and its standard error)
// at the pixels it traced (AO.rays > 0), each the same bits as --ao raytraced's there.
struct AoTraced {
    Plane<float> ao, stderr_plane;
    uint64_t pixels = 0;  // traced this frame (0: the planes hold nothing of this frame)
};

// N point lights inside the scene's bounds, where the view sees it: inside the bounding box of the
// scene's vertices that lie in the view frustum (all of the scene's bounds when none does), so a
// huge ground plane does not scatter them out of sight. Positions and colours are counter-based
// random numbers (core/random.h) of the light index, so light i is the same for every N > i.
// Each has a finite range, 6% of that box's diagonal, and intensity 0.6 range^2 (candela).
std::vector<Light> scattered_lights(const Scene& scene, const View& view, int count);

// Every buffer a frame can produce, in buffers.exr order (frame_planes(), frame/planes.h, less the
// planes that are only inputs of other passes): G-buffer channels, then AO planes.
struct BufferInfo { std::string name; std::vector<std::string> exr_names; std::string description; };
const std::vector<BufferInfo>& buffer_names();

// What the scene (and settings) call for, decided before the graph is built. See frame_rules().
struct FrameNeeds {
    bool lights = false;        // any light: the light loop runs, shading reads N
    bool specular = false;      // any drawn material has k_s > 0 (and there are lights)
    bool ambient = false;       // L_a > 0: the ambient term, and AO if a method is chosen
    bool ao = false;            // an AO pass feeds shading or a target
    bool masked = false;        // any MASK material: the alpha test runs during rasterization
    bool spot = false;          // any spot light: cone evaluation
    bool blend = false;         // any drawn BLEND material: the transparent pass runs
    bool emission = false;      // any drawn emissive (or unlit) material: the emission channel, added to beauty
    bool baked_occlusion = false;  // any drawn material with an occlusionTexture (and uvs): the occlusion channel
    bool normal_map = false;    // any drawn material with a normalTexture (and uvs): Ng differs from N
    bool uvs = false;           // the scene has TEXCOORD_0: the uv channel
    // Derived from the above and the settings, once, for the declarations and inspect_pixel.
    bool light_culling = false;    // --light-culling tiled or clustered: the light lists
    bool supersampled = false;     // --ssaa K > 1: the passes shade beauty.ss, ssaa_resolve makes beauty
    bool count_overdraw = false;   // the overdraw buffer is a target (or --no-cull)
    bool ssdo_shading = false;     // SSDO's terms replace the ambient term in shading
    bool ao_shading = false;       // AO (not SSDO) scales the ambient term in shading
    bool baked_occlusion_shading = false;  // the occlusion channel scales the ambient term
};
// The rules, one line each, as text for `obscura plan` and the docs.
std::vector<std::string> frame_rules();

class Frame {
public:
    // Declares and compiles the graph. Throws Error on a bad buffer name or camera index.
    Frame(const Scene& scene, const FrameSettings& settings);
    ~Frame();
    Frame(const Frame&) = delete;  // passes hold pointers into the frame's own planes
    Frame& operator=(const Frame&) = delete;
    void render();  // executes the graph

    // Size the passes render at: settings.width x settings.height times settings.ssaa.
    int render_width() const { return settings.width * settings.ssaa; }
    int render_height() const { return settings.height * settings.ssaa; }
    // After render(): for output pixel (x, y), each pass's inputs and outputs there as text
    // (--pixel). Replays the pixel's tile; reads what the passes left. Error when outside the image.
    std::string inspect_pixel(int x, int y) const;

    const Scene& scene;
    FrameSettings settings;
    View view;
    FrameNeeds needs;
    FrameGraph graph;
    std::vector<Light> lights;  // the scene's, plus the default key light if added
    vec3 ambient{0.0f};

    // Storage the graph's resources point to (allocated only when live).
    VisibilityBuffer vis;
    GBuffer gb;
    AoOutput ao;
    // --ao-resolution half or quarter: the AO pass's planes at the low resolution (resources only then).
    GBuffer ao_low_gb;
    AoOutput ao_low_out;
    AoLowResolution ao_low;
    Plane<float> ao_stderr;
    Plane<float> ao_confidence;  // --ao hybrid: compute_ao_confidence's plane
    Plane<float> ao_rays;        // occlusion rays traced per pixel (AO.rays): adaptive ray-traced AO, or --ao hybrid
    Plane<float> direct[3];  // direct diffuse light, for SSDO's bounce
    Plane<float> z2, n2[3];  // the second depth layer (--ao-layers 2): Z2, N2
    Plane<float> beauty[3];     // the output image (settings.width x settings.height)
    Plane<float> beauty_ss[3];  // the supersampled image when ssaa > 1
    LightLists light_lists;     // tiled or clustered lists, when culling
    AoGuardBand ao_band;        // only with --ao-guard-band and a screen-space method
    // The guard band the AO pass used, in pixels of the render size (0 without one), after render().
    int ao_guard_band() const { return ao_plan_.guard_band ? ao_band.pixels : 0; }
    // The frame's AO, decided once (frame/ao_plan.h): what every AO pass, report and warning reads.
    const AoPlan& ao_plan() const { return ao_plan_; }
    std::vector<ShadingLight> shading_lights;  // prepared once per render

    // Deferred, and nothing reads the screen's visibility buffer (no transparent pass, no overdraw
    // target, one depth layer, !settings.keep_visibility): `rasterize` only bins, and the merged
    // gbuffer.* pass rasterizes each tile into a tile-local buffer and resolves it on the spot.
    bool fused_resolve() const { return fused_; }
    bool is_live(const std::string& resource) const;
    // The live non-G-buffer planes for buffers.exr (AO and friends), with their EXR names.
    std::vector<ExtraPlane> extra_planes() const;
    // Every requested buffer that is live (names from buffer_names()).
    std::vector<std::string> requested_buffers() const { return targets_; }
    uint64_t gbuffer_bytes() const;  // bytes of the live G-buffer channels and AO planes
    uint64_t total_bytes() const;    // all live per-pixel resources (visibility, beauty...)

private:
    // The passes, by stage, in declaration order (frame.cpp, passes_*.cpp, ssaa_resolve.cpp).
    bool can_produce(const PlaneInfo& plane) const;  // the plane table's `when`, for this frame
    void declare();
    void declare_resources();
    void declare_raster();           // rasterize (deferred) or zprepass
    void declare_gbuffer_resolve();  // one resolve pass per G-buffer channel
    void resolve_fused(PassContext& ctx, GBuffer& gb, uint64_t& covered);  // the merged resolve when fused_
    void declare_ao();
    void declare_ao_band();          // rasterize.band (--ao-guard-band)
    void declare_light_culling();
    void declare_shading();          // shade (deferred) or forward.shade (forward-zprepass)
    void declare_ssaa_resolve();
    void add_ssdo(PassContext& ctx, const GBuffer& gb, const PlaneGroup& colour) const;
    void read_occlusion(PassBuilder& b) const;
    void declare_hybrid_ao();        // ao.hybrid, ao.confidence, ao.trace, ao.merge (passes_ao.cpp)
    void count_screen_space_ao(PassContext& ctx, const AoStats& st, bool ssdo) const;
    // The resources' handles, set by declare_resources(); what the passes' bodies resolve through ctx.
    struct Handles {
        Handle<const Scene> scene;
        Handle<VisibilityBuffer> visibility;
        Handle<RasterScratch> bins;  // fused_resolve(): what rasterize leaves for the fused tile loop
        Handle<GBufferChannel> channel[int(Channel::Count)];
        Handle<PlaneGroup> ao, ao_raw, ao_stderr, ao_rays, ssdo_direct, ssdo_indirect, direct;
        Handle<PlaneGroup> ao_confidence;
        Handle<PlaneGroup> z2, n2;  // the second depth layer (ao_plan_.layers == 2)
        Handle<PlaneGroup> beauty, beauty_ss;
        Handle<PlaneGroup> colour;  // what the shading passes write: beauty, or beauty.ss when supersampling
        Handle<LightLists> light_lists;
        Handle<AoGuardBand> ao_band;
        Handle<GBuffer> ao_low_gb;     // valid only with --ao-resolution half or quarter
        Handle<AoOutput> ao_low;
        Handle<AoTraced> ao_traced;    // valid only with --ao hybrid
    } res_;
    AoPlan ao_plan_;
    AoFrameFacts ao_facts() const;  // what plan_ao is told about this frame
    std::string orthographic_camera_text() const;  // "camera N 'name' is orthographic"
    GBufferChannel channels_[int(Channel::Count)];
    std::deque<PlaneGroup> groups_;  // payloads of the PlaneGroup handles (a deque: stable addresses)
    std::vector<std::string> targets_;
    int resolve_passes_run_ = 0;  // resolve passes executed so far this frame (see declare())
    ChannelSet live_channels_;
    ChannelSet merged_writes_;  // the channels the resolve passes run so far were allowed to write
    std::unique_ptr<RayScene> rays_;
    AoTraced ao_traced_;  // --ao hybrid: the ao.traced resource's payload
    std::unique_ptr<RasterScratch> raster_scratch_;  // clip-space vertices and bins, kept across frames
    // fused_resolve(): the bins `rasterize` hands to the gbuffer.* pass, apart from raster_scratch_,
    // which rasterize.band may rebin in between.
    std::unique_ptr<RasterScratch> fused_scratch_;
    TileVisibility tile_vis_;  // fused_resolve(): the resolve pass's tile-local visibility buffers
    TileGBuffers tile_rows_;   // and its one-row G-buffer staging (TileResolver)
    bool fused_ = false;
    SurfaceRaster surface_;
    // --ao-layers 2 (ao_plan_.layers): the rasterizing pass also draws the second layer.
    SecondLayer second_layer_;       // its bound's scratch
    VisibilityBuffer vis2_;          // its visibility buffer
    GBuffer gb2_;                    // its resolved Z and N, copied to z2 and n2
    std::vector<uint8_t> blend_;         // per triangle: BLEND material (drawn by the transparent pass)
    std::vector<uint32_t> blend_order_;  // BLEND triangles, back to front
    float cluster_near_ = 0, cluster_far_ = 0;
    void declare_forward();
    void declare_transparent();
    void refuse_unsupported_orthographic() const;  // Error naming the camera for what has no parallel projection
    void raster_options(RasterOptions& options, bool count_overdraw) const;
    ForwardInputs forward_inputs(vec3 ambient_light, const Plane<float>* occlusion, const LightLists* lists, Plane<float>* colour) const;
    std::string material_inputs(uint32_t triangle, float b1, float b2, bool back_facing) const;  // for inspect_pixel
};

// Bytes per pixel of the whole frame if every channel were allocated (for the up-front memory check).
uint64_t worst_case_bytes_per_pixel();
}  // namespace obscura
