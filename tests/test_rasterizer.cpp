// Rasterizer: watertight fill rule, clipping, culling, interpolation and determinism. The
// fill-rule cases mirror the Khronos CTS groups (fill_rules.basic_quad, .projected, .clipped_full).
#include <tbb/global_control.h>

#include <cmath>
#include <random>

#include "rasterizer/rasterizer.h"
#include "test_support.h"

using namespace obscura;

namespace {
constexpr float kPi = 3.14159265358979f;

struct Mesh {
    std::vector<ClipVertex> v;
    std::vector<uint32_t> idx;
    uint32_t add(float x, float y, float w = 1.0f) {
        v.push_back({x * w, y * w, w});
        return uint32_t(v.size() - 1);
    }
    void tri(uint32_t a, uint32_t b, uint32_t c) { idx.insert(idx.end(), {a, b, c}); }
};

VisibilityBuffer draw(const Mesh& m, int w, int h, CullMode cull = CullMode::None, RasterStats* stats = nullptr) {
    RasterOptions o;
    o.cull = cull;
    o.count_fragments = true;
    VisibilityBuffer vis;
    RasterStats s;
    rasterize_clip_space(m.v, m.idx, w, h, 0.01f, o, vis, s);
    if (stats) *stats = s;
    return vis;
}

// Pixels with count 0, 1 and more than 1.
struct Coverage { int empty = 0, once = 0, twice = 0; };
Coverage coverage(const VisibilityBuffer& vis) {
    Coverage c;
    for (uint32_t n : vis.fragments.data) (n == 0 ? c.empty : n == 1 ? c.once : c.twice)++;
    return c;
}

// A grid of quads sharing edges, rotated by `angle` about the screen centre, in NDC.
Mesh rotated_grid(int cells, float extent, float angle, float w_jitter_seed = -1.0f) {
    Mesh m;
    std::mt19937 rng(uint32_t(w_jitter_seed >= 0 ? w_jitter_seed * 1000 : 1));
    std::uniform_real_distribution<float> wd(0.1f, 4.0f);
    float c = std::cos(angle), s = std::sin(angle);
    for (int j = 0; j <= cells; ++j)
        for (int i = 0; i <= cells; ++i) {
            float x = (float(i) / cells * 2.0f - 1.0f) * extent, y = (float(j) / cells * 2.0f - 1.0f) * extent;
            float w = w_jitter_seed >= 0 ? wd(rng) : 1.0f;
            m.add(c * x - s * y, s * x + c * y, w);
        }
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i) {
            uint32_t a = uint32_t(j * (cells + 1) + i), b = a + 1, d = a + uint32_t(cells + 1), e = d + 1;
            m.tri(a, b, e);  // counter-clockwise in NDC
            m.tri(a, e, d);
        }
    return m;
}
}  // namespace

// fill_rules.basic_quad / basic_quad_reverse: no pixel covered twice anywhere on a shared edge.
TEST(FillRule, RotatedQuadGridCoversNoPixelTwice) {
    for (int k = 0; k < 24; ++k) {
        float angle = float(k) * kPi / 23.0f;
        for (bool reverse : {false, true}) {
            Mesh m = rotated_grid(7, 0.7f, angle);
            if (reverse)
                for (size_t t = 0; t < m.idx.size(); t += 3) std::swap(m.idx[t + 1], m.idx[t + 2]);
            Coverage c = coverage(draw(m, 97, 83));
            EXPECT_EQ(c.twice, 0) << "angle " << angle << (reverse ? " reversed" : "");
            EXPECT_GT(c.once, 1000);
        }
    }
}

// The same with random w in [0.1, 4] per vertex (fill_rules.projected): the projected mesh is
// still a partition of its outline, so still no pixel twice.
TEST(FillRule, ProjectedGridWithRandomW) {
    for (int k = 0; k < 16; ++k) {
        Mesh m = rotated_grid(6, 0.8f, float(k) * 0.37f, float(k));
        Coverage c = coverage(draw(m, 64, 64));
        EXPECT_EQ(c.twice, 0) << "case " << k;
    }
}

// fill_rules.clipped_full: a quad far larger than the screen (so it is clipped against the guard
// band), rotated: every pixel exactly once.
TEST(FillRule, ClippedFullScreenQuadCoversEveryPixelOnce) {
    for (int k = 0; k < 32; ++k) {
        Mesh m = rotated_grid(1, 400.0f, float(k) * kPi / 31.0f);
        RasterStats st;
        Coverage c = coverage(draw(m, 61, 47, CullMode::None, &st));
        EXPECT_EQ(c.empty, 0) << "rotation " << k;
        EXPECT_EQ(c.twice, 0) << "rotation " << k;
        EXPECT_EQ(st.triangles_clipped, 2u);
    }
}

// A fan of thin triangles around a centre covers a disk with every covered pixel exactly once.
TEST(FillRule, FanOfThinTrianglesIsWatertight) {
    Mesh m;
    uint32_t centre = m.add(0.013f, -0.021f);
    const int n = 720;
    std::vector<uint32_t> rim;
    for (int i = 0; i < n; ++i) rim.push_back(m.add(0.9f * std::cos(2 * kPi * i / n), 0.9f * std::sin(2 * kPi * i / n)));
    for (int i = 0; i < n; ++i) m.tri(centre, rim[size_t(i)], rim[size_t((i + 1) % n)]);
    Coverage c = coverage(draw(m, 128, 128));
    EXPECT_EQ(c.twice, 0);
    EXPECT_GT(c.once, int(0.9 * 0.9 * kPi / 4 * 128 * 128 * 0.95));
}

// A triangle and a pixel centre exactly on the shared edge: exactly one triangle takes it.
TEST(FillRule, PixelCentreOnSharedEdgeBelongsToOneTriangle) {
    // In a 4x4 image pixel centres are at NDC +-0.25, +-0.75; the diagonal through (0,0) hits two.
    Mesh m;
    uint32_t a = m.add(-1, -1), b = m.add(1, -1), c = m.add(1, 1), d = m.add(-1, 1);
    m.tri(a, b, c);
    m.tri(a, c, d);
    Coverage cov = coverage(draw(m, 4, 4));
    EXPECT_EQ(cov.once, 16);
}

TEST(Culling, BackFacesAreCulledFrontFacesDrawn) {
    Mesh ccw;
    ccw.tri(ccw.add(-0.5f, -0.5f), ccw.add(0.5f, -0.5f), ccw.add(0.0f, 0.5f));
    Mesh cw = ccw;
    std::swap(cw.idx[1], cw.idx[2]);
    EXPECT_GT(coverage(draw(ccw, 32, 32, CullMode::Back)).once, 0);
    EXPECT_EQ(coverage(draw(cw, 32, 32, CullMode::Back)).once, 0);
    EXPECT_EQ(coverage(draw(ccw, 32, 32, CullMode::Front)).once, 0);
    EXPECT_GT(coverage(draw(cw, 32, 32, CullMode::Front)).once, 0);
    EXPECT_EQ(coverage(draw(cw, 32, 32, CullMode::None)).once, coverage(draw(ccw, 32, 32, CullMode::None)).once);
}

TEST(Clipping, TriangleBehindTheCameraProducesNothing) {
    Mesh m;
    m.v = {{-1, -1, -1}, {1, -1, -2}, {0, 1, -1.5f}};
    m.idx = {0, 1, 2};
    RasterStats st;
    Coverage c = coverage(draw(m, 32, 32, CullMode::None, &st));
    EXPECT_EQ(c.once + c.twice, 0);
    EXPECT_EQ(st.triangles_drawn, 0u);
}

// A floor quad from under the camera to far ahead crosses the near plane; after clipping it must
// cover exactly the pixels below the horizon row, with finite depth everywhere.
TEST(Clipping, FloorCrossingTheNearPlaneCoversBelowTheHorizon) {
    // View space: floor y = -1, z from -10 (behind) to 1000. Clip: x = v.x, y = v.y (90 degree fov), w = v.z.
    Mesh m;
    auto add_view = [&](float x, float y, float z) {
        m.v.push_back({x, y, z});
        return uint32_t(m.v.size() - 1);
    };
    uint32_t a = add_view(-1e4f, -1, -10), b = add_view(1e4f, -1, -10), c = add_view(1e4f, -1, 1000), d = add_view(-1e4f, -1, 1000);
    m.tri(a, c, b);
    m.tri(a, d, c);
    RasterStats st;
    VisibilityBuffer vis = draw(m, 64, 64, CullMode::None, &st);
    EXPECT_GE(st.triangles_clipped, 2u);
    EXPECT_EQ(coverage(vis).twice, 0);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            // Pixel centre direction: y_ndc = 1 - (y + 0.5) / 32; the floor at depth z has y_ndc = -1/z.
            float y_ndc = 1.0f - (float(y) + 0.5f) / 32.0f;
            bool below = y_ndc < -1.0f / 1000.0f;
            uint32_t n = vis.fragments.at(x, y);
            if (y_ndc < -0.01f) {
                EXPECT_EQ(n, 1u) << x << "," << y;
            }
            if (!below) {
                EXPECT_EQ(n, 0u) << x << "," << y;
            }
            if (n) {
                EXPECT_TRUE(std::isfinite(vis.inv_w.at(x, y)) && vis.inv_w.at(x, y) > 0.0f);
            }
        }
}

// Perspective-correct barycentrics against the exact ray-plane intersection.
TEST(Interpolation, PerspectiveCorrectBarycentricsMatchExactReference) {
    // A triangle tilted in depth: vertices in view space.
    vec3 p[3] = {{-2, -1, 2}, {3, -1, 9}, {0, 2, 5}};
    Mesh m;
    for (auto& q : p) m.v.push_back({q.x, q.y, q.z});
    m.idx = {0, 1, 2};
    VisibilityBuffer vis = draw(m, 80, 60);
    int checked = 0;
    vec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
    for (int y = 0; y < 60; ++y)
        for (int x = 0; x < 80; ++x) {
            if (vis.triangle.at(x, y) == kNoTriangle) continue;
            vec3 dir((float(x) + 0.5f) / 40.0f - 1.0f, 1.0f - (float(y) + 0.5f) / 30.0f, 1.0f);
            float t = glm::dot(n, p[0]) / glm::dot(n, dir);
            vec3 hit = dir * t;
            // Use the solved barycentrics: hit = p0 + b1 (p1-p0) + b2 (p2-p0).
            glm::mat3 M(p[1] - p[0], p[2] - p[0], n);
            vec3 sol = glm::inverse(M) * (hit - p[0]);
            EXPECT_NEAR(vis.b1.at(x, y), sol.x, 2e-4f);
            EXPECT_NEAR(vis.b2.at(x, y), sol.y, 2e-4f);
            EXPECT_NEAR(1.0f / vis.inv_w.at(x, y), t, 2e-4f * t);
            ++checked;
        }
    EXPECT_GT(checked, 300);
}

TEST(Determinism, IdenticalBuffersForOneTwoAndFiveThreads) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f), wz(0.2f, 5.0f);
    Mesh m;
    for (int i = 0; i < 3000; ++i) {
        uint32_t a = m.add(u(rng), u(rng), wz(rng)), b = m.add(u(rng), u(rng), wz(rng)), c = m.add(u(rng), u(rng), wz(rng));
        m.tri(a, b, c);
    }
    auto render = [&](int threads) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        return draw(m, 200, 150);
    };
    VisibilityBuffer one = render(1), two = render(2), five = render(5);
    for (const VisibilityBuffer* o : {&two, &five}) {
        EXPECT_EQ(one.triangle.data, o->triangle.data);
        EXPECT_EQ(one.inv_w.data, o->inv_w.data);
        EXPECT_EQ(one.b1.data, o->b1.data);
        EXPECT_EQ(one.b2.data, o->b2.data);
        EXPECT_EQ(one.fragments.data, o->fragments.data);
    }
}

TEST(Degenerate, ZeroAreaAndNonFiniteTrianglesProduceNoFragments) {
    Mesh m;
    m.tri(m.add(-0.5f, -0.5f), m.add(0.5f, 0.5f), m.add(0.0f, 0.0f));  // collinear
    m.tri(m.add(0.1f, 0.1f), m.add(0.1f, 0.1f), m.add(0.3f, 0.1f));     // repeated vertex
    m.v.push_back({NAN, 0, 1});
    m.v.push_back({0.5f, 0.5f, 1});
    m.v.push_back({INFINITY, -0.5f, 1});
    m.idx.insert(m.idx.end(), {uint32_t(m.v.size() - 3), uint32_t(m.v.size() - 2), uint32_t(m.v.size() - 1)});
    Coverage c = coverage(draw(m, 50, 50));
    EXPECT_EQ(c.once + c.twice, 0);
}
