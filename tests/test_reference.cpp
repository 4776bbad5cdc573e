// Tests of the Embree ground truth: primary visibility against analytic planes, and ray-traced AO
// against closed forms (derived below by the Nusselt analog), its convergence rate, robustness (open
// floor, contact, thin geometry, a million units from the origin) and determinism.
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "core/error.h"
#include "gbuffer/gbuffer.h"
#include "reference/low_discrepancy.h"
#include "reference/reference.h"
#include "scene/scene.h"
#include "ao_test_support.h"
#include "test_support.h"

namespace obscura {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr float kInf = std::numeric_limits<float>::infinity();

// ---- Scene building, directly into the Scene arrays ----------------------------------------
void add_triangle_mesh(Scene& s, const std::vector<dvec3>& p, const std::vector<uint32_t>& idx) {
    if (s.materials.empty()) s.materials.push_back(Material{});
    uint32_t base = uint32_t(s.positions.size());
    uint32_t object = s.triangle_object.empty() ? 0u : s.triangle_object.back() + 1u;
    for (const dvec3& v : p) {
        s.positions.push_back(v);
        s.normals.push_back(vec3(0, 0, 1));  // unused by the reference
    }
    for (size_t i = 0; i < idx.size(); i += 3) {
        for (int k = 0; k < 3; ++k) s.indices.push_back(base + idx[i + size_t(k)]);
        s.triangle_material.push_back(0);
        s.triangle_object.push_back(object);
    }
}
void add_quad(Scene& s, dvec3 a, dvec3 b, dvec3 c, dvec3 d) { add_triangle_mesh(s, {a, b, c, d}, {0, 1, 2, 0, 2, 3}); }
// The plane y = height, as a quad of half-size 1e3 (an "infinite" plane at AO scales).
void add_floor(Scene& s, double height, dvec3 shift = dvec3(0.0)) {
    const double e = 1e3;
    add_quad(s, shift + dvec3(-e, height, -e), shift + dvec3(-e, height, e), shift + dvec3(e, height, e), shift + dvec3(e, height, -e));
}
// The plane x = 0 from y = -1 up to 1e3.
void add_wall_x0(Scene& s, dvec3 shift = dvec3(0.0)) {
    const double e = 1e3;
    add_quad(s, shift + dvec3(0, -1, -e), shift + dvec3(0, e, -e), shift + dvec3(0, e, e), shift + dvec3(0, -1, e));
}
// UV sphere (latitudes from the bottom pole), keeping bands with polar angle <= max_polar.
void add_sphere(Scene& s, dvec3 centre, double radius, int lat, int lon, double max_polar = kPi) {
    std::vector<dvec3> p;
    std::vector<uint32_t> idx;
    for (int j = 0; j <= lat; ++j) {
        double phi = kPi * j / lat;  // 0 at the bottom pole
        for (int k = 0; k <= lon; ++k) {
            double th = 2.0 * kPi * k / lon;
            p.push_back(centre + radius * dvec3(std::sin(phi) * std::cos(th), -std::cos(phi), std::sin(phi) * std::sin(th)));
        }
    }
    for (int j = 0; j < lat; ++j) {
        if (kPi * (j + 1) / lat > max_polar + 1e-9) break;
        for (int k = 0; k < lon; ++k) {
            uint32_t a = uint32_t(j * (lon + 1) + k), b = a + 1, c = a + uint32_t(lon + 1), d = c + 1;
            if (j > 0) idx.insert(idx.end(), {a, b, d});
            if (j < lat - 1) idx.insert(idx.end(), {a, d, c});
        }
    }
    add_triangle_mesh(s, p, idx);
}

// ---- Views and a G-buffer traced with the reference itself (ao_test_support.h) -------------------
using namespace obscura::testing;

// World position of a covered pixel, reconstructed exactly as the reference pass does.
dvec3 world_position(const View& view, const GBuffer& gb, int x, int y) {
    vec3 v = view.unproject(x + 0.5f, y + 0.5f, gb.depth.at(x, y));
    return view.eye + dvec3(view.right * v.x + view.up * v.y + view.forward * v.z);
}
vec3 pixel_normal(const GBuffer& gb, int x, int y) { return {gb.normal[0].at(x, y), gb.normal[1].at(x, y), gb.normal[2].at(x, y)}; }

struct AoResult {
    Plane<float> ao, se;
    AoStats stats;
    RayCounts counts;
};
AoResult run_ao(const RayScene& rs, const View& view, const GBuffer& gb, int samples, float radius) {
    AoSettings s;
    s.method = AoMethod::Raytraced;
    s.samples = samples;
    s.radius = radius;
    AoResult r;
    compute_raytraced_ao(rs, s, view, gb, r.ao, r.se, r.stats, &r.counts);
    return r;
}

// ---- Closed forms ---------------------------------------------------------------------------
// wall_occlusion (ao_test_support.h): the floor point at distance h from an infinite wall.

// Per-pixel comparison of a scene whose every covered pixel has a closed form (exact(x, y) < 0
// skips the pixel): each error within 4 standard errors, and the mean error (bias) within 3
// standard errors of the mean. The standard error is the larger of the estimated one and the
// i.i.d. one of the exact value, sqrt(O (1 - O) / N): where every sample agreed the estimate is
// 0 although a small O may simply have had no hit yet.
struct Comparison {
    int pixels = 0;
    double mean_error = 0, rmse = 0, max_abs = 0, mean_se = 0, bias_bound = 0;
};
template <class Exact>
Comparison compare(const View& view, const GBuffer& gb, const AoResult& r, int samples, Exact exact) {
    Comparison c;
    double sum = 0, sum2 = 0, se2 = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            if (!gb.covered(size_t(y) * size_t(view.width) + size_t(x))) continue;
            double e = exact(x, y);
            if (e < 0.0) continue;
            double err = double(r.ao.at(x, y)) - e;
            double se = std::max(double(r.se.at(x, y)), std::sqrt(e * (1.0 - e) / samples));
            EXPECT_LE(std::fabs(err), 4.0 * se + 1e-6) << "pixel " << x << "," << y << " exact " << e;
            sum += err;
            sum2 += err * err;
            se2 += se * se;
            c.max_abs = std::max(c.max_abs, std::fabs(err));
            c.mean_se += se;
            ++c.pixels;
        }
    if (c.pixels > 0) {
        c.mean_error = sum / c.pixels;
        c.rmse = std::sqrt(sum2 / c.pixels);
        c.mean_se /= c.pixels;
        c.bias_bound = 3.0 * std::sqrt(se2) / c.pixels;
    }
    EXPECT_GT(c.pixels, 0);
    EXPECT_LE(std::fabs(c.mean_error), c.bias_bound);
    return c;
}

// The floor-and-wall scene and its closed form: a floor pixel's distance to the wall is -x, a
// wall pixel's distance to the floor is y, and both see an infinite perpendicular plane.
struct WallCase {
    Scene scene;
    View view;
    WallCase(int w, int h, dvec3 shift = dvec3(0.0)) {
        add_floor(scene, 0.0, shift);
        add_wall_x0(scene, shift);
        view = look_at_traced(shift + dvec3(-2.2, 1.4, 0.6), shift + dvec3(-0.5, 0.1, -0.2), w, h, 70.0f);
    }
    static double exact(const View& view, const GBuffer& gb, int x, int y, double d, dvec3 shift = dvec3(0.0)) {
        dvec3 p = world_position(view, gb, x, y) - shift;
        vec3 n = pixel_normal(gb, x, y);
        if (n.y > 0.99f) return wall_occlusion(-p.x, d);
        if (n.x < -0.99f) return wall_occlusion(p.y, d);
        return -1.0;
    }
};

// ---- Tests ----------------------------------------------------------------------------------
TEST(LowDiscrepancy, ScrambledSobolIsAZeroTwoNet) {
    // Every 2^m prefix puts exactly one point in each elementary interval 2^-a x 2^-(m-a).
    const int m = 8, n = 1 << m;
    for (uint32_t seed : {1u, 12345u}) {
        uint32_t s0 = pcg_hash(seed), s1 = pcg_hash(seed + 7u);
        for (int a = 0; a <= m; ++a) {
            std::vector<int> count(size_t(n), 0);
            for (int i = 0; i < n; ++i) {
                vec2 u = ld::owen_sobol_2d(uint32_t(i), s0, s1);
                int cx = int(u.x * float(1 << a)), cy = int(u.y * float(1 << (m - a)));
                ++count[size_t(cx * (1 << (m - a)) + cy)];
            }
            for (int c : count) ASSERT_EQ(c, 1) << "a = " << a;
        }
    }
}

TEST(LowDiscrepancy, VectorLoopMatchesScalarSamples) {
    const int n = 100;
    std::vector<uint32_t> table(n);
    ld::sobol_dim1_reversed_table(n, table.data());
    std::vector<float> x(n), y(n), z(n);
    double max_trig_error = 0.0;
    for (uint32_t pixel = 0; pixel < 64; ++pixel) {
        uint32_t s0 = pcg_hash(pixel), s1 = pcg_hash(pixel + 1000u);
        ld::cosine_hemisphere_samples(n, table.data(), s0, s1, x.data(), y.data(), z.data());
        for (int k = 0; k < n; ++k) {
            vec2 u = ld::owen_sobol_2d(uint32_t(k), s0, s1);
            vec3 l = ld::cosine_hemisphere(u);
            ASSERT_EQ(l.x, x[size_t(k)]);
            ASSERT_EQ(l.y, y[size_t(k)]);
            ASSERT_EQ(l.z, z[size_t(k)]);
            EXPECT_NEAR(double(l.x) * l.x + double(l.y) * l.y + double(l.z) * l.z, 1.0, 1e-6);
            // Against libm: the concentric map with std::cos / std::sin in double.
            double ox = 2.0 * u.x - 1.0, oy = 2.0 * u.y - 1.0, r, th;
            if (std::fabs(ox) > std::fabs(oy)) {
                r = ox;
                th = kPi / 4 * oy / ox;
            } else {
                r = oy;
                th = kPi / 2 - kPi / 4 * ox / oy;
            }
            max_trig_error = std::max({max_trig_error, std::fabs(r * std::cos(th) - l.x), std::fabs(r * std::sin(th) - l.y)});
        }
    }
    EXPECT_LT(max_trig_error, 5e-7);
}

TEST(RayScene, PrimaryDepthMatchesAnalyticPlane) {
    Scene scene;
    add_floor(scene, 0.0);
    View view = look_at_traced(dvec3(0.3, 1.5, 2.0), dvec3(0.0, 0.0, -1.0), 64, 48, 60.0f);
    RayScene rs(scene, view);
    EXPECT_EQ(rs.triangle_count(), 2u);
    int hits = 0, misses = 0;
    for (int y = 0; y < view.height; ++y)
        for (int x = 0; x < view.width; ++x) {
            float px = x + 0.5f, py = y + 0.5f;
            vec3 v = view.unproject(px, py, 1.0f);
            dvec3 dir = dvec3(view.right) * double(v.x) + dvec3(view.up) * double(v.y) + dvec3(view.forward) * double(v.z);
            // Ray eye + t dir with view-space depth t (dir has unit forward component).
            double t = dir.y < 0.0 ? -view.eye.y / dir.y : std::numeric_limits<double>::infinity();
            double depth_exact = t * glm::dot(dir, dvec3(view.forward));
            float depth = rs.primary_depth(view, px, py);
            uint32_t tri = rs.primary_triangle(view, px, py);
            if (std::isfinite(depth_exact) && depth_exact < 1e3 * 0.5) {
                ++hits;
                EXPECT_NEAR(depth, depth_exact, 1e-5 * depth_exact) << x << "," << y;
                EXPECT_LT(tri, 2u);
            } else if (!std::isfinite(depth_exact)) {
                ++misses;
                EXPECT_EQ(depth, kInf);
                EXPECT_EQ(tri, 0xffffffffu);
            }
        }
    EXPECT_GT(hits, 1000);
    EXPECT_GT(misses, 100);
}

TEST(RayScene, NearAndFarClipLikeTheRasterizer) {
    Scene scene;
    add_floor(scene, 0.0);
    View view = look_at_traced(dvec3(0, 1, 0), dvec3(0, 0, 0), 3, 3, 30.0f, vec3(0, 0, -1));
    RayScene rs(scene, view);
    EXPECT_NEAR(rs.primary_depth(view, 1.5f, 1.5f), 1.0f, 1e-6f);
    view.znear = 1.5f;
    EXPECT_EQ(rs.primary_depth(view, 1.5f, 1.5f), kInf);
    view.znear = 1e-3f;
    view.zfar = 0.5f;
    EXPECT_EQ(rs.primary_depth(view, 1.5f, 1.5f), kInf);
}

TEST(RayScene, RejectsBadScenes) {
    Scene scene;
    add_floor(scene, 0.0);
    scene.positions[1].y = std::nan("");
    EXPECT_THROW(RayScene(scene, dvec3(0.0)), Error);
    Scene bad_index;
    add_floor(bad_index, 0.0);
    bad_index.indices[4] = 99;
    EXPECT_THROW(RayScene(bad_index, dvec3(0.0)), Error);
    Scene empty;
    RayScene rs(empty, dvec3(0.0));  // an empty scene is valid: every ray misses
    View view = look_at_traced(dvec3(0, 1, 0), dvec3(0, 0, 1), 4, 4);
    EXPECT_EQ(rs.primary_depth(view, 2, 2), kInf);
    RayScene moved(std::move(rs));
    EXPECT_EQ(moved.triangle_count(), 0u);
}

TEST(RaytracedAo, OpenFloorIsExactlyUnoccluded) {
    Scene scene;
    add_floor(scene, 0.0);
    // A low camera: the far floor is seen at grazing angles, hundreds of units away, where a
    // naive epsilon offset fails first. The top rows are sky.
    View view = look_at_traced(dvec3(0.1, 0.7, 0.2), dvec3(3.0, 0.0, -8.0), 64, 64, 70.0f);
    RayScene rs(scene, view);
    GBuffer gb = trace_gbuffer(rs, view);
    int covered = 0, background = 0;
    for (size_t i = 0; i < gb.depth.data.size(); ++i) (gb.covered(i) ? covered : background)++;
    ASSERT_GT(covered, 1000);
    ASSERT_GT(background, 100);
    for (int n : {1, 7, 64, 256}) {
        for (float radius : {0.5f, 1e4f}) {
            AoResult r = run_ao(rs, view, gb, n, radius);
            for (size_t i = 0; i < r.ao.data.size(); ++i) {
                ASSERT_EQ(r.ao.data[i], 0.0f) << "pixel " << i << " n " << n << " radius " << radius;
                if (gb.covered(i)) {
                    ASSERT_EQ(r.se.data[i], n > 1 ? 0.0f : 0.5f);
                } else {
                    ASSERT_EQ(r.se.data[i], 0.0f);
                }
            }
            EXPECT_EQ(r.stats.pixels, uint64_t(covered));
            EXPECT_EQ(r.stats.samples_per_pixel, n);
            EXPECT_EQ(r.counts.occlusion, uint64_t(covered) * uint64_t(n));
            EXPECT_EQ(r.counts.primary, uint64_t(covered));
        }
    }
}

TEST(RaytracedAo, RasterizerDepthErrorCausesNoAcne) {
    // A rasterizer's interpolated depth is off the true surface by more than rounding. Push every
    // depth 1e-4 (relative) behind the floor: the reconstructed points are then below it, and only
    // the projection onto the primary ray's triangle keeps the open floor at O = 0.
    Scene scene;
    add_floor(scene, 0.0);
    View view = look_at_traced(dvec3(0.1, 0.7, 0.2), dvec3(3.0, 0.0, -8.0), 64, 64, 70.0f);
    RayScene rs(scene, view);
    GBuffer gb = trace_gbuffer(rs, view);
    for (size_t i = 0; i < gb.depth.data.size(); ++i)
        if (gb.covered(i)) gb.depth.data[i] *= 1.0f + 1e-4f;
    AoResult r = run_ao(rs, view, gb, 64, 0.5f);
    for (size_t i = 0; i < r.ao.data.size(); ++i) ASSERT_EQ(r.ao.data[i], 0.0f) << "pixel " << i;
}

TEST(RaytracedAo, WallMatchesClosedForm) {
    WallCase wc(64, 64);
    RayScene rs(wc.scene, wc.view);
    GBuffer gb = trace_gbuffer(rs, wc.view);
    const int n = 256;
    const float d = 1.0f;
    AoResult r = run_ao(rs, wc.view, gb, n, d);
    Comparison c = compare(wc.view, gb, r, n, [&](int x, int y) { return WallCase::exact(wc.view, gb, x, y, d); });
    RecordProperty("wall_rmse", std::to_string(c.rmse));
    std::printf("wall d=1, N=%d: %d px, bias %.2e (bound %.2e), RMSE %.4f, max %.4f, mean stderr %.4f\n", n, c.pixels,
                c.mean_error, c.bias_bound, c.rmse, c.max_abs, c.mean_se);
    EXPECT_GT(c.pixels, 2000);
    // Owen-scrambled Sobol: the actual error is well below the i.i.d. standard error.
    EXPECT_LT(c.rmse, 0.5 * c.mean_se);
}

TEST(RaytracedAo, ConvergesFasterThanMonteCarlo) {
    // Wall with d = 1: the occluded set is a circular segment, not aligned with the strata (a
    // boundary on a stratum edge would show no error at all and prove nothing). RMSE over every
    // pixel with 0 < O < 1 against the closed form.
    WallCase wc(64, 64);
    RayScene rs(wc.scene, wc.view);
    GBuffer gb = trace_gbuffer(rs, wc.view);
    const float d = 1.0f;
    std::vector<double> log_n, log_err;
    for (int n : {16, 64, 256, 1024}) {
        AoResult r = run_ao(rs, wc.view, gb, n, d);
        double sum2 = 0, iid2 = 0;
        int count = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                if (!gb.covered(size_t(y) * 64 + size_t(x))) continue;
                double e = WallCase::exact(wc.view, gb, x, y, d);
                if (!(e > 0.01 && e < 0.99)) continue;
                double err = r.ao.at(x, y) - e;
                sum2 += err * err;
                iid2 += e * (1 - e) / n;
                ++count;
            }
        double rmse = std::sqrt(sum2 / count);
        std::printf("N=%5d: %d px, RMSE %.5f (i.i.d. would be %.5f)\n", n, count, rmse, std::sqrt(iid2 / count));
        log_n.push_back(std::log(double(n)));
        log_err.push_back(std::log(rmse));
    }
    double mx = std::accumulate(log_n.begin(), log_n.end(), 0.0) / log_n.size();
    double my = std::accumulate(log_err.begin(), log_err.end(), 0.0) / log_err.size();
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < log_n.size(); ++i) {
        sxy += (log_n[i] - mx) * (log_err[i] - my);
        sxx += (log_n[i] - mx) * (log_n[i] - mx);
    }
    double slope = sxy / sxx;
    std::printf("convergence exponent: RMSE ~ N^%.3f (Monte Carlo: -0.5; Owen-scrambled nets, 2D edges: -0.75)\n", slope);
    RecordProperty("convergence_exponent", std::to_string(slope));
    EXPECT_LT(slope, -0.6);
}

TEST(RaytracedAo, CeilingMatchesClosedForm) {
    Scene scene;
    add_floor(scene, 0.0);
    add_floor(scene, 1.0);  // the ceiling
    View view = look_at_traced(dvec3(0.0, 0.5, 0.0), dvec3(1.0, 0.2, 0.3), 48, 48, 90.0f);
    RayScene rs(scene, view);
    GBuffer gb = trace_gbuffer(rs, view);
    const int n = 256;
    for (float d : {1.25f, 2.0f, 0.9f}) {
        AoResult r = run_ao(rs, view, gb, n, d);
        double exact = std::max(0.0, 1.0 - 1.0 / (double(d) * d));
        Comparison c = compare(view, gb, r, n, [&](int, int) { return exact; });
        EXPECT_EQ(c.pixels, 48 * 48);
        std::printf("ceiling h=1 d=%.2f: O=%.4f, mean error %.2e, RMSE %.4f\n", d, exact, c.mean_error, c.rmse);
    }
}

TEST(RaytracedAo, BowlBottomMatchesClosedForm) {
    // Bottom of a spherical bowl of radius R and depth D, no distance limit: O = D / (2R).
    const double R = 1.0;
    for (double depth_fraction : {1.0, 0.5}) {
        Scene scene;
        double max_polar = std::acos(1.0 - depth_fraction);  // D = R (1 - cos phi)
        add_sphere(scene, dvec3(0, R, 0), R, 120, 240, max_polar);
        View view = look_at_traced(dvec3(0, 3.0, 0), dvec3(0, 0, 0), 17, 17, 4.0f, vec3(0, 0, -1));
        RayScene rs(scene, view);
        GBuffer gb = trace_gbuffer(rs, view);
        const int n = 4096;
        AoResult r = run_ao(rs, view, gb, n, 1e4f);
        double exact = depth_fraction * R / (2.0 * R);
        // The centre pixel looks straight down at the pole; its neighbours are within 0.01 R of it.
        for (int y = 7; y <= 9; ++y)
            for (int x = 7; x <= 9; ++x) {
                ASSERT_TRUE(gb.covered(size_t(y) * 17 + size_t(x)));
                EXPECT_NEAR(r.ao.at(x, y), exact, 3.0 * r.se.at(x, y) + 0.004) << "D/R " << depth_fraction;
            }
        std::printf("bowl D/R=%.1f: centre O=%.4f (exact %.4f, stderr %.4f)\n", depth_fraction, r.ao.at(8, 8), exact, r.se.at(8, 8));
    }
}

TEST(RaytracedAo, ClosedSphereMatchesClosedForm) {
    // Any point inside a closed sphere: O = min(1, d^2 / (4 R^2)).
    Scene scene;
    add_sphere(scene, dvec3(0.0), 1.0, 120, 240);
    View view = look_at_traced(dvec3(0.2, 0.1, -0.3), dvec3(1.0, 0.3, 0.2), 48, 48, 75.0f);
    RayScene rs(scene, view);
    GBuffer gb = trace_gbuffer(rs, view);
    const int n = 256;
    for (float d : {1.5f, 1.0f, 2.5f}) {
        AoResult r = run_ao(rs, view, gb, n, d);
        double exact = std::min(1.0, double(d) * d / 4.0);
        // The polyhedron's chords are shorter than the sphere's by up to (1 - cos(pi/120)) ~ 3e-4.
        Comparison c = compare(view, gb, r, n, [&](int, int) { return exact; });
        EXPECT_EQ(c.pixels, 48 * 48);
        std::printf("closed sphere d=%.1f: O=%.4f, mean error %.2e, RMSE %.4f\n", d, exact, c.mean_error, c.rmse);
    }
}

TEST(RaytracedAo, PointTouchingWallIsHalfOccluded) {
    // A 1x1 view whose pixel centre hits the line where the floor meets the wall (distance 0):
    // with any limit d, half of the cosine-weighted hemisphere is the wall. Both normals.
    Scene scene;
    add_floor(scene, 0.0);
    add_wall_x0(scene);
    View view = look_at_traced(dvec3(-1.0, 1.0, 0.25), dvec3(0.0, 0.0, 0.25), 1, 1, 10.0f);
    RayScene rs(scene, view);
    for (vec3 n : {vec3(0, 1, 0), vec3(-1, 0, 0)}) {
        GBuffer gb;
        gb.width = gb.height = 1;
        gb.background_depth = view.zfar;
        gb.depth = Plane<float>(1, 1, rs.primary_depth(view, 0.5f, 0.5f));
        ASSERT_NEAR(gb.depth.data[0], std::sqrt(2.0f), 1e-5f);
        for (int c = 0; c < 3; ++c) gb.normal[c] = Plane<float>(1, 1, n[c]);
        for (float d : {0.3f, 1e3f}) {
            AoResult r = run_ao(rs, view, gb, 1024, d);
            EXPECT_NEAR(r.ao.data[0], 0.5f, 0.01f) << "normal " << n.x << "," << n.y << " d " << d;
        }
    }
}

TEST(RaytracedAo, ClosedThinWalledRoomIsFullyOccluded) {
    // Six zero-thickness quads: a ray that slipped through an edge or a wall would read as open.
    Scene scene;
    const double a = 2.0, h = 2.5;
    add_quad(scene, {-a, 0, -a}, {a, 0, -a}, {a, 0, a}, {-a, 0, a});
    add_quad(scene, {-a, h, -a}, {-a, h, a}, {a, h, a}, {a, h, -a});
    add_quad(scene, {-a, 0, -a}, {-a, h, -a}, {a, h, -a}, {a, 0, -a});
    add_quad(scene, {-a, 0, a}, {a, 0, a}, {a, h, a}, {-a, h, a});
    add_quad(scene, {-a, 0, -a}, {-a, 0, a}, {-a, h, a}, {-a, h, -a});
    add_quad(scene, {a, 0, -a}, {a, h, -a}, {a, h, a}, {a, 0, a});
    for (dvec3 shift : {dvec3(0.0), dvec3(1e6, -2e6, 1e6)}) {
        Scene moved = scene;
        for (dvec3& p : moved.positions) p += shift;
        View view = look_at_traced(shift + dvec3(1.5, 2.0, 1.2), shift + dvec3(-2.0, 0.0, -1.9), 48, 48, 100.0f);
        RayScene rs(moved, view);
        GBuffer gb = trace_gbuffer(rs, view);
        AoResult r = run_ao(rs, view, gb, 256, 100.0f);
        for (size_t i = 0; i < r.ao.data.size(); ++i) {
            ASSERT_TRUE(gb.covered(i));
            ASSERT_EQ(r.ao.data[i], 1.0f) << "pixel " << i << " shift " << shift.x;
        }
    }
}

TEST(RaytracedAo, ThinPlateDoesNotLeak) {
    // A plate 1e-3 thick at height 0.5 over a floor. Its top face is open (O = 0 exactly); its
    // bottom face sees the floor as a ceiling at h = 0.5: O = 1 - h^2/d^2. An offset that crossed
    // the plate would swap the two. Also a million units from the origin, where float world
    // positions are 0.06 apart and only camera-relative positions keep the plate.
    for (dvec3 shift : {dvec3(0.0), dvec3(-1e6, 1e6, 3e6)}) {
        Scene scene;
        add_floor(scene, 0.0, shift);
        const double e = 5.0, t = 1e-3;
        add_quad(scene, shift + dvec3(-e, 0.5, -e), shift + dvec3(-e, 0.5, e), shift + dvec3(e, 0.5, e), shift + dvec3(e, 0.5, -e));
        add_quad(scene, shift + dvec3(-e, 0.5 + t, -e), shift + dvec3(-e, 0.5 + t, e), shift + dvec3(e, 0.5 + t, e),
                 shift + dvec3(e, 0.5 + t, -e));
        const float d = 0.6f;
        {
            View view = look_at_traced(shift + dvec3(0.0, 1.5, 0.0), shift + dvec3(1.0, 0.5, 0.5), 32, 32, 60.0f);
            RayScene rs(scene, view);
            GBuffer gb = trace_gbuffer(rs, view);
            AoResult r = run_ao(rs, view, gb, 128, d);
            for (size_t i = 0; i < r.ao.data.size(); ++i) {
                ASSERT_TRUE(gb.covered(i));
                ASSERT_EQ(r.ao.data[i], 0.0f) << "top, pixel " << i;
            }
        }
        {
            View view = look_at_traced(shift + dvec3(0.0, 0.25, 0.0), shift + dvec3(1.0, 0.5, 0.5), 32, 32, 60.0f);
            RayScene rs(scene, view);
            GBuffer gb = trace_gbuffer(rs, view);
            AoResult r = run_ao(rs, view, gb, 128, d);
            double exact = 1.0 - 0.25 / (double(d) * d);
            int bottom = 0;
            for (int y = 0; y < 32; ++y)
                for (int x = 0; x < 32; ++x)
                    if (pixel_normal(gb, x, y).y < -0.99f) {
                        ++bottom;
                        EXPECT_NEAR(r.ao.at(x, y), exact, 4.0 * r.se.at(x, y) + 1.0 / 128);
                    }
            EXPECT_GT(bottom, 300);
        }
    }
}

TEST(RaytracedAo, MillionUnitsFromOriginMatchesOrigin) {
    const dvec3 shift(1e6 + 0.37, 1e6 - 0.21, -1e6 + 0.13);
    WallCase at_origin(64, 64), far_away(64, 64, shift);
    RayScene rs0(at_origin.scene, at_origin.view), rs1(far_away.scene, far_away.view);
    GBuffer gb0 = trace_gbuffer(rs0, at_origin.view), gb1 = trace_gbuffer(rs1, far_away.view);
    const int n = 128;
    const float d = 1.0f;
    AoResult r0 = run_ao(rs0, at_origin.view, gb0, n, d), r1 = run_ao(rs1, far_away.view, gb1, n, d);
    double sum = 0, max_diff = 0;
    for (size_t i = 0; i < r0.ao.data.size(); ++i) {
        ASSERT_EQ(gb0.covered(i), gb1.covered(i));
        double diff = std::fabs(double(r0.ao.data[i]) - r1.ao.data[i]);
        sum += diff;
        max_diff = std::max(max_diff, diff);
    }
    std::printf("million units: mean |difference| %.2e, max %.2e\n", sum / r0.ao.data.size(), max_diff);
    EXPECT_LE(sum / r0.ao.data.size(), 1e-3);
    EXPECT_LE(max_diff, 3.0 / n);
    compare(far_away.view, gb1, r1, n, [&](int x, int y) { return WallCase::exact(far_away.view, gb1, x, y, d, shift); });
}

TEST(RaytracedAo, BitIdenticalForAnyThreadCount) {
    // The BVH is built under each thread count too, as a frame does: a floor with spheres of
    // ~30k triangles, enough for Embree's parallel builders.
    Scene scene;
    add_floor(scene, 0.0);
    for (int i = 0; i < 4; ++i) add_sphere(scene, dvec3(-1.5 + i, 0.45, -0.5 * i), 0.45, 40, 96);
    View view = look_at_traced(dvec3(0.0, 2.0, 3.0), dvec3(0.0, 0.2, -0.8), 150, 100, 60.0f);  // partial edge tiles
    auto run = [&](int threads) {
        tbb::global_control control(tbb::global_control::max_allowed_parallelism, size_t(threads));
        RayScene rs(scene, view);
        GBuffer gb = trace_gbuffer(rs, view);
        return run_ao(rs, view, gb, 64, 0.5f);
    };
    AoResult r1 = run(1), r2 = run(2);
    ASSERT_EQ(r1.ao.data.size(), r2.ao.data.size());
    EXPECT_EQ(std::memcmp(r1.ao.data.data(), r2.ao.data.data(), r1.ao.bytes()), 0);
    EXPECT_EQ(std::memcmp(r1.se.data.data(), r2.se.data.data(), r1.se.bytes()), 0);
    double mean = 0;
    for (float o : r1.ao.data) mean += o;
    EXPECT_GT(mean / r1.ao.data.size(), 0.01);  // the spheres and their contact shadows are seen
}

TEST(RaytracedAo, RawBatchTracesTheSameRays) {
    WallCase wc(96, 80);
    RayScene rs(wc.scene, wc.view);
    GBuffer gb = trace_gbuffer(rs, wc.view);
    AoSettings s;
    s.samples = 48;  // not a divisor of the call size
    s.radius = 1.0f;
    AoResult r = run_ao(rs, wc.view, gb, s.samples, s.radius);
    AoRayBatch batch = generate_ao_rays(rs, s, wc.view, gb);
    EXPECT_EQ(batch.rays.size(), r.counts.occlusion);
    uint64_t expected = 0;
    for (float o : r.ao.data) expected += uint64_t(std::lround(o * s.samples));
    for (int rep = 0; rep < 2; ++rep) {
        reset_ao_rays(batch);
        trace_ao_rays_raw(rs, batch);
        EXPECT_EQ(count_occluded(batch), expected);
    }
    EXPECT_GT(raw_occlusion_rays_per_second(rs, batch, 1), 0.0);
}

TEST(RaytracedAo, RejectsBadSettings) {
    WallCase wc(8, 8);
    RayScene rs(wc.scene, wc.view);
    GBuffer gb = trace_gbuffer(rs, wc.view);
    EXPECT_THROW(run_ao(rs, wc.view, gb, 0, 1.0f), Error);
    EXPECT_THROW(run_ao(rs, wc.view, gb, 4, 0.0f), Error);
    View other = wc.view;
    other.width = 9;
    EXPECT_THROW(run_ao(rs, other, gb, 4, 1.0f), Error);
}
}  // namespace
}  // namespace obscura
