#pragma once
// What the AO tests share: their views, G-buffers made without the renderer (ray cast through
// analytic geometry in double, or traced with the reference's own rays), the floor-and-wall
// closed form they check against, and a bitwise plane comparison.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "gbuffer/gbuffer.h"
#include "ssao/ao_settings.h"

namespace obscura::testing {
// The screen-space methods, written out here rather than taken from is_screen_space, so that the
// tests that loop over them (and the test of the predicate, test_ssao.cpp) do not depend on it.
inline constexpr AoMethod kScreenSpaceMethods[] = {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao,
                                                   AoMethod::Ssdo};

// A perspective view from eye towards target; right = forward x up_hint, up completing the frame.
inline View look_at(dvec3 eye, dvec3 target, int w, int h, float yfov_deg = 60.0f, vec3 up_hint = vec3(0, 1, 0)) {
    View v;
    v.width = w; v.height = h; v.eye = eye;
    v.forward = glm::normalize(vec3(target - eye));
    v.right = glm::normalize(glm::cross(v.forward, up_hint));
    v.up = glm::cross(v.right, v.forward);
    v.tan_half_y = std::tan(yfov_deg * 0.5f * 3.14159265f / 180.f);
    v.tan_half_x = v.tan_half_y * float(w) / float(h);
    return v;
}

// The view the ray-traced tests use: up is up_hint made orthogonal to forward (Gram-Schmidt), and
// explicit near and far planes (the far plane is the traced G-buffer's background depth).
inline View look_at_traced(dvec3 eye, dvec3 target, int w, int h, float yfov_deg = 60.0f, vec3 up_hint = vec3(0, 1, 0)) {
    View v;
    v.width = w;
    v.height = h;
    v.eye = eye;
    v.forward = glm::normalize(vec3(target - eye));
    v.up = glm::normalize(up_hint - glm::dot(up_hint, v.forward) * v.forward);
    v.right = glm::cross(v.forward, v.up);
    v.tan_half_y = std::tan(0.5f * yfov_deg * float(M_PI) / 180.0f);
    v.tan_half_x = v.tan_half_y * float(w) / float(h);
    v.znear = 1e-3f;
    v.zfar = 1e5f;
    return v;
}

// Depth and normal planes from primary rays: the normal is the hit triangle's geometric normal
// turned toward the viewer, as a rasterizer with flat normals would produce. Rays is a RayScene
// (reference/reference.h); a parameter so that tests without the reference library can include this.
template <class Rays>
GBuffer trace_gbuffer(const Rays& rs, const View& view) {
    GBuffer gb;
    gb.width = view.width;
    gb.height = view.height;
    gb.background_depth = view.zfar;
    gb.depth = Plane<float>(view.width, view.height, view.zfar);
    for (auto& n : gb.normal) n = Plane<float>(view.width, view.height, 0.0f);
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            float depth;
            uint32_t tri;
            if (!rs.primary_hit(view, x + 0.5f, y + 0.5f, depth, tri)) continue;
            const vec3 v = view.unproject(x + 0.5f, y + 0.5f, 1.0f);
            const vec3 dir = view.right * v.x + view.up * v.y + view.forward * v.z;
            vec3 n = rs.geometric_normal(tri);
            if (glm::dot(n, dir) > 0.0f) n = -n;
            gb.depth.at(x, y) = depth;
            for (int c = 0; c < 3; ++c) gb.normal[c].at(x, y) = n[c];
        }
    return gb;
}

// Nusselt analog (Malley's method run backwards): cosine-weighted directions are uniform in area
// over the unit disk they project to in the tangent plane, so O = (area of the disk's directions
// that hit within d) / pi. A floor point at distance h from an infinite wall, distance limit d: a
// direction hits iff its component towards the wall is at least c = h / d, a circular segment of
// area acos c - c sqrt(1 - c^2). O = 0 from h = d on; h <= 0 is on the wall's foot, O = 1/2.
inline double wall_occlusion(double h, double d) {
    const double c = std::max(0.0, h / d);
    return c >= 1.0 ? 0.0 : (std::acos(c) - c * std::sqrt(1.0 - c * c)) / M_PI;
}

// Two empty planes (a method's SSDO planes when it is not SSDO) are the same bits; memcmp is not
// called on them, since an empty vector's data() may be null.
inline bool same_bits(const Plane<float>& a, const Plane<float>& b) {
    return a.width == b.width && a.height == b.height && a.data.size() == b.data.size() &&
           (a.data.empty() || std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0);
}

// ---- G-buffers ray cast through analytic geometry, in double -----------------------------------
struct Prim {
    enum Kind { Plane, Box, Sphere, Well } kind;
    // plane: point, normal; box: min, max; sphere: centre, (radius, 0, 0); well: centre of its
    // opening (the ground y = a.y around it), (radius R, depth D, 0)
    dvec3 a, b;
    vec3 albedo{0.8f};
    vec3 light{0.f};  // direct radiance written to Synthetic::direct
};

struct Synthetic {
    View view;
    GBuffer gb;
    Plane<float> direct[3];
    std::vector<Prim> prims;
};

// Nearest hit along o + t d (t > 0); returns t and the normal facing the ray's origin.
inline bool intersect(const Prim& p, dvec3 o, dvec3 d, double& t, dvec3& n) {
    if (p.kind == Prim::Plane) {
        double dn = glm::dot(d, p.b);
        if (std::abs(dn) < 1e-15) return false;
        t = glm::dot(p.a - o, p.b) / dn;
        n = dn < 0 ? p.b : -p.b;
        return t > 1e-9;
    }
    if (p.kind == Prim::Box) {
        double t0 = -1e300, t1 = 1e300;
        int axis = 0;
        for (int i = 0; i < 3; ++i) {
            double inv = 1.0 / d[i];
            double ta = (p.a[i] - o[i]) * inv, tb = (p.b[i] - o[i]) * inv;
            if (ta > tb) std::swap(ta, tb);
            if (ta > t0) { t0 = ta; axis = i; }
            t1 = std::min(t1, tb);
        }
        if (t0 > t1 || t0 <= 1e-9) return false;
        t = t0;
        n = dvec3(0.0);
        n[axis] = d[axis] > 0 ? -1.0 : 1.0;
        return true;
    }
    if (p.kind == Prim::Well) {
        // The ground y = a.y outside radius R, the inner wall (normal towards the axis) and the bottom
        // disk at a.y - D: the nearest of the three.
        const double R = p.b.x, D = p.b.y, y0 = p.a.y;
        bool any = false;
        t = 1e300;
        auto radial2 = [&](double tt) { dvec3 q = o + tt * d - p.a; return q.x * q.x + q.z * q.z; };
        if (std::abs(d.y) > 1e-15) {
            double tg = (y0 - o.y) / d.y, tb = (y0 - D - o.y) / d.y;
            if (tg > 1e-9 && radial2(tg) >= R * R && tg < t) { t = tg; n = dvec3(0, d.y < 0 ? 1 : -1, 0); any = true; }
            if (tb > 1e-9 && radial2(tb) < R * R && tb < t) { t = tb; n = dvec3(0, d.y < 0 ? 1 : -1, 0); any = true; }
        }
        dvec3 q = o - p.a;
        double A = d.x * d.x + d.z * d.z, B = q.x * d.x + q.z * d.z, C = q.x * q.x + q.z * q.z - R * R, disc = B * B - A * C;
        if (A > 1e-30 && disc >= 0)
            for (double tw : {(-B - std::sqrt(disc)) / A, (-B + std::sqrt(disc)) / A}) {
                dvec3 hp = o + tw * d;
                if (tw > 1e-9 && hp.y <= y0 && hp.y >= y0 - D && tw < t) {
                    dvec3 radial = glm::normalize(dvec3(hp.x - p.a.x, 0, hp.z - p.a.z));
                    t = tw; n = glm::dot(radial, d) > 0 ? -radial : radial; any = true;
                }
            }
        return any;
    }
    dvec3 oc = o - p.a;
    double r = p.b.x, bq = glm::dot(oc, d), c = glm::dot(oc, oc) - r * r, disc = bq * bq - glm::dot(d, d) * c;
    if (disc < 0) return false;
    t = (-bq - std::sqrt(disc)) / glm::dot(d, d);
    if (t <= 1e-9) return false;
    n = glm::normalize(o + t * d - p.a);
    return true;
}

// Z, N, P and albedo (and the direct radiance planes) of the nearest primitive through each pixel
// centre; the background reads depth 1e30 and zeros.
inline Synthetic render(const View& view, const std::vector<Prim>& prims) {
    Synthetic s;
    s.view = view; s.prims = prims;
    const int w = view.width, h = view.height;
    GBuffer& gb = s.gb;
    gb.width = w; gb.height = h;
    gb.background_depth = 1e30f;
    gb.depth = Plane<float>(w, h, gb.background_depth);
    for (int c = 0; c < 3; ++c) {
        gb.normal[c] = Plane<float>(w, h);
        gb.position[c] = Plane<float>(w, h);
        gb.albedo[c] = Plane<float>(w, h);
        s.direct[c] = Plane<float>(w, h);
    }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            vec3 r = view.unproject(float(x) + 0.5f, float(y) + 0.5f, 1.0f);  // view-space ray, z = 1
            dvec3 dir = dvec3(view.right) * double(r.x) + dvec3(view.up) * double(r.y) + dvec3(view.forward);
            double best = 1e300;
            dvec3 bn(0.0);
            const Prim* hit = nullptr;
            for (const Prim& p : prims) {
                double t; dvec3 n;
                if (intersect(p, view.eye, dir, t, n) && t < best) { best = t; bn = n; hit = &p; }
            }
            if (!hit) continue;
            // dir has unit component along forward, so t is the view-space depth.
            gb.depth.at(x, y) = float(best);
            for (int c = 0; c < 3; ++c) {
                gb.normal[c].at(x, y) = float(bn[c]);
                gb.position[c].at(x, y) = float((view.eye + best * dir)[c]);
                gb.albedo[c].at(x, y) = hit->albedo[c];
                s.direct[c].at(x, y) = hit->light[c];
            }
        }
    return s;
}

inline Prim floor_plane(double y = 0.0) { return {Prim::Plane, dvec3(0, y, 0), dvec3(0, 1, 0)}; }
}  // namespace obscura::testing
