// RayScene: the Scene's triangles in an Embree 3 BVH, origin-relative in float.
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>
#include <string>

#include <embree3/rtcore.h>

#include "core/error.h"
#include "reference/reference.h"
#include "scene/scene.h"

namespace obscura {
static_assert(sizeof(OcclusionRay) == sizeof(RTCRay) && alignof(OcclusionRay) == alignof(RTCRay));
static_assert(offsetof(OcclusionRay, tnear) == offsetof(RTCRay, tnear) && offsetof(OcclusionRay, dir_x) == offsetof(RTCRay, dir_x) &&
              offsetof(OcclusionRay, tfar) == offsetof(RTCRay, tfar) && offsetof(OcclusionRay, flags) == offsetof(RTCRay, flags));

namespace {
const char* error_name(RTCError code) {
    switch (code) {
        case RTC_ERROR_NONE: return "no error";
        case RTC_ERROR_UNKNOWN: return "unknown error";
        case RTC_ERROR_INVALID_ARGUMENT: return "invalid argument";
        case RTC_ERROR_INVALID_OPERATION: return "invalid operation";
        case RTC_ERROR_OUT_OF_MEMORY: return "out of memory";
        case RTC_ERROR_UNSUPPORTED_CPU: return "unsupported CPU";
        case RTC_ERROR_CANCELLED: return "cancelled";
    }
    return "unknown error code";
}
}  // namespace

struct RayScene::Impl {
    dvec3 origin{0.0};
    // Vertices as Embree reads them (shared buffer): 3 floats each, plus one float of padding
    // because Embree loads the last vertex with a 16-byte read.
    std::vector<float> vertices;
    std::vector<uint32_t> indices;
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;

    // Embree reports errors through a C callback, possibly from its build threads; throwing
    // through Embree's frames is not allowed, so the callback records the first error and the
    // calling code throws it at the next check.
    mutable std::mutex error_mutex;
    mutable std::string error;

    static void on_error(void* user, RTCError code, const char* message) {
        auto* self = static_cast<Impl*>(user);
        std::lock_guard<std::mutex> lock(self->error_mutex);
        if (self->error.empty()) self->error = std::string("Embree: ") + error_name(code) + (message ? std::string(": ") + message : "");
    }
    void check() const {
        std::string message;
        {
            std::lock_guard<std::mutex> lock(error_mutex);
            message.swap(error);
        }
        if (!message.empty()) throw Error(message);
    }
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
    vec3 vertex(uint32_t tri, int k) const {
        const float* v = &vertices[size_t(indices[size_t(tri) * 3 + size_t(k)]) * 3];
        return {v[0], v[1], v[2]};
    }
};

RayScene::RayScene(const Scene& scene, dvec3 origin, const RaySceneOptions& options) : impl_(std::make_unique<Impl>()) {
    Impl& im = *impl_;
    im.origin = origin;
    if (!all_finite(origin)) throw Error("ray scene: origin is not finite");
    if (scene.indices.size() % 3 != 0) throw Error("ray scene: index count is not a multiple of 3");

    im.vertices.resize(scene.positions.size() * 3 + 1, 0.0f);
    for (size_t i = 0; i < scene.positions.size(); ++i) {
        if (!all_finite(scene.positions[i])) throw Error("ray scene: position " + std::to_string(i) + " is not finite");
        // Subtract in double, round once: the precision is that of the distance to the origin.
        vec3 rel(scene.positions[i] - origin);
        im.vertices[i * 3 + 0] = rel.x;
        im.vertices[i * 3 + 1] = rel.y;
        im.vertices[i * 3 + 2] = rel.z;
    }
    im.indices = scene.indices;
    for (size_t i = 0; i < im.indices.size(); ++i)
        if (im.indices[i] >= scene.positions.size()) throw Error("ray scene: index " + std::to_string(i) + " is out of range");

    im.device = rtcNewDevice(nullptr);
    if (!im.device) throw Error(std::string("Embree: cannot create a device: ") + error_name(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(im.device, &Impl::on_error, &im);

    im.scene = rtcNewScene(im.device);
    im.check();
    rtcSetSceneFlags(im.scene, options.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE);
    rtcSetSceneBuildQuality(im.scene, options.high_quality_bvh ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
    size_t triangles = im.indices.size() / 3;
    if (triangles > 0) {
        RTCGeometry geom = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
        im.check();
        rtcSetGeometryBuildQuality(geom, options.high_quality_bvh ? RTC_BUILD_QUALITY_HIGH : RTC_BUILD_QUALITY_MEDIUM);
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, im.vertices.data(), 0, 3 * sizeof(float),
                                   scene.positions.size());
        rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, im.indices.data(), 0, 3 * sizeof(uint32_t),
                                   triangles);
        rtcCommitGeometry(geom);
        // One geometry, so Embree's primID is the Scene's triangle index.
        rtcAttachGeometryByID(im.scene, geom, 0);
        rtcReleaseGeometry(geom);
    }
    rtcCommitScene(im.scene);
    im.check();
}

RayScene::~RayScene() = default;
RayScene::RayScene(RayScene&&) noexcept = default;
RayScene& RayScene::operator=(RayScene&&) noexcept = default;

dvec3 RayScene::origin() const { return impl_->origin; }
size_t RayScene::triangle_count() const { return impl_->indices.size() / 3; }
void RayScene::check_errors() const { impl_->check(); }
vec3 RayScene::vertex(uint32_t triangle, int k) const { return impl_->vertex(triangle, k); }

vec3 RayScene::geometric_normal(uint32_t triangle) const {
    dvec3 v0(impl_->vertex(triangle, 0)), v1(impl_->vertex(triangle, 1)), v2(impl_->vertex(triangle, 2));
    dvec3 n = glm::cross(v1 - v0, v2 - v0);
    double len = std::sqrt(glm::dot(n, n));
    if (!(len > 0.0) || !std::isfinite(len)) return vec3(0.0f);
    return vec3(n / len);
}

bool RayScene::intersect(vec3 org, vec3 dir, float tnear, float tfar, Hit& hit) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    RTCRayHit rh;
    rh.ray.org_x = org.x;
    rh.ray.org_y = org.y;
    rh.ray.org_z = org.z;
    rh.ray.tnear = tnear;
    rh.ray.dir_x = dir.x;
    rh.ray.dir_y = dir.y;
    rh.ray.dir_z = dir.z;
    rh.ray.time = 0.0f;
    rh.ray.tfar = tfar;
    rh.ray.mask = 0xffffffffu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit.t = rh.ray.tfar;
    hit.triangle = rh.hit.primID;
    return true;
}

void RayScene::occluded(OcclusionRay* rays, size_t count) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;  // hemisphere rays of many pixels
    constexpr size_t kMaxPerCall = 1u << 20;                  // M is an unsigned int
    for (size_t first = 0; first < count; first += kMaxPerCall) {
        size_t m = count - first < kMaxPerCall ? count - first : kMaxPerCall;
        rtcOccluded1M(impl_->scene, &context, reinterpret_cast<RTCRay*>(rays + first), unsigned(m), sizeof(OcclusionRay));
    }
}

bool RayScene::primary_hit(const View& view, float px, float py, float& depth, uint32_t& triangle) const {
    // The direction with view-space z = 1: its ray parameter t is the view-space depth itself,
    // and [znear, zfar] in t is the rasterizer's clip range.
    // Orthographic: the ray starts on the eye plane at the pixel and runs along the view axis.
    vec3 v = view.ray_direction(px, py);
    vec3 dir = view.right * v.x + view.up * v.y + view.forward * v.z;
    vec3 org(view.eye - impl_->origin);
    if (view.orthographic) {
        vec3 o = view.ray_origin(px, py);
        org += view.right * o.x + view.up * o.y;
    }
    Hit hit;
    if (!intersect(org, dir, view.znear, view.zfar, hit)) {
        depth = std::numeric_limits<float>::infinity();
        triangle = 0xffffffffu;
        return false;
    }
    depth = hit.t;
    triangle = hit.triangle;
    return true;
}

float RayScene::primary_depth(const View& view, float px, float py) const {
    float depth;
    uint32_t triangle;
    primary_hit(view, px, py, depth, triangle);
    return depth;
}

uint32_t RayScene::primary_triangle(const View& view, float px, float py) const {
    float depth;
    uint32_t triangle;
    primary_hit(view, px, py, depth, triangle);
    return triangle;
}
}  // namespace obscura
