// Rasterizer conformance with exact expectations, after the Khronos VK-GL-CTS groups
// (fill_rules.basic_quad, .basic_quad_reverse, .projected, .clipped_full, .clipped_partly,
// clipping.complementarity, culling.*, interpolation.projected) plus randomised meshes.
//
// Unlike the CTS (which only bounds overdraw), every case here knows the exact coverage of every
// pixel. Vertices are placed on the rasterizer's 1/256-pixel grid, so snapping is exact, and the
// expected coverage of a convex polygon is computed in this file with integer arithmetic:
// a pixel centre is covered iff it is strictly inside every edge, or exactly on edges that are all
// top or left edges (ARCHITECTURE.md, "Coverage"). A triangulation of a convex polygon under the
// top-left rule covers exactly the polygon's own top-left coverage (each pixel once), which is what
// "watertight" means; the tests check the per-triangle sum and the union against the rasterizer.
// tests/test_rasterizer.cpp has the first, looser versions of these groups; none is repeated here.
#include <tbb/global_control.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "frame/frame.h"
#include "rasterizer/rasterizer.h"
#include "scene/scene.h"
#include "test_support.h"

using namespace obscura;

namespace {
constexpr int64_t kSub = 256;  // sub-pixel steps per pixel (rasterizer: 8 bits)
constexpr double kPi = 3.14159265358979323846;

struct P { int64_t x, y; };  // a point on the 1/256-pixel grid, screen space, y down
bool operator==(P a, P b) { return a.x == b.x && a.y == b.y; }
int64_t orient(P a, P b, P p) { return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x); }

// Exact pixel-centre coverage of a convex polygon given with positive orientation (orient > 0
// inside): +1 per covered pixel into `count`.
void add_polygon_coverage(const std::vector<P>& poly, int w, int h, std::vector<int>& count) {
    if (poly.size() < 3) return;
    int64_t lo_x = poly[0].x, hi_x = lo_x, lo_y = poly[0].y, hi_y = lo_y;
    for (P p : poly) lo_x = std::min(lo_x, p.x), hi_x = std::max(hi_x, p.x), lo_y = std::min(lo_y, p.y), hi_y = std::max(hi_y, p.y);
    int x0 = int(std::clamp<int64_t>(lo_x / kSub - 1, 0, w)), x1 = int(std::clamp<int64_t>(hi_x / kSub + 1, -1, w - 1));
    int y0 = int(std::clamp<int64_t>(lo_y / kSub - 1, 0, h)), y1 = int(std::clamp<int64_t>(hi_y / kSub + 1, -1, h - 1));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            P c{x * kSub + kSub / 2, y * kSub + kSub / 2};
            bool in = true;
            for (size_t i = 0; i < poly.size() && in; ++i) {
                P a = poly[i], b = poly[(i + 1) % poly.size()];
                int64_t e = orient(a, b, c);
                int64_t dx = b.x - a.x, dy = b.y - a.y;
                bool top_left = dy < 0 || (dy == 0 && dx > 0);
                in = e > 0 || (e == 0 && top_left);
            }
            if (in) ++count[size_t(y) * size_t(w) + size_t(x)];
        }
}
// The same for a triangle in either winding (zero-area triangles cover nothing).
void add_triangle_coverage(P a, P b, P c, int w, int h, std::vector<int>& count) {
    int64_t o = orient(a, b, c);
    if (o > 0) add_polygon_coverage({a, b, c}, w, h, count);
    if (o < 0) add_polygon_coverage({a, c, b}, w, h, count);
}

// Convex hull with positive orientation, collinear points removed (Andrew's monotone chain).
std::vector<P> convex_hull(std::vector<P> pts) {
    std::sort(pts.begin(), pts.end(), [](P a, P b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
    pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
    if (pts.size() < 3) return {};
    std::vector<P> hull(2 * pts.size());
    size_t k = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        while (k >= 2 && orient(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
        while (k >= t && orient(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    hull.resize(k - 1);
    return hull.size() >= 3 ? hull : std::vector<P>{};
}

// A mesh built on the sub-pixel grid, converted to clip space for a w x h image with a chosen w
// per vertex (x = ndc * w), so the rasterizer's divide and snap land back exactly on the grid.
struct GridMesh {
    std::vector<P> p;
    std::vector<float> w;
    std::vector<uint32_t> idx;
    uint32_t add(P q, float wq = 1.0f) {
        p.push_back(q);
        w.push_back(wq);
        return uint32_t(p.size() - 1);
    }
    void tri(uint32_t a, uint32_t b, uint32_t c) { idx.insert(idx.end(), {a, b, c}); }
    std::vector<ClipVertex> clip(int width, int height) const {
        std::vector<ClipVertex> v;
        for (size_t i = 0; i < p.size(); ++i) {
            double nx = double(p[i].x) / double(kSub * width) * 2.0 - 1.0, ny = 1.0 - double(p[i].y) / double(kSub * height) * 2.0;
            v.push_back({float(nx * w[i]), float(ny * w[i]), w[i]});
        }
        return v;
    }
    std::vector<int> expected(int width, int height) const {
        std::vector<int> c(size_t(width) * size_t(height), 0);
        for (size_t t = 0; t < idx.size(); t += 3) add_triangle_coverage(p[idx[t]], p[idx[t + 1]], p[idx[t + 2]], width, height, c);
        return c;
    }
};

struct Drawn {
    VisibilityBuffer vis;
    RasterStats stats;
};
Drawn draw_clip(const std::vector<ClipVertex>& v, const std::vector<uint32_t>& idx, int width, int height,
                CullMode cull = CullMode::None, float znear = 1e-4f, const std::vector<uint8_t>* double_sided = nullptr) {
    RasterOptions o;
    o.cull = cull;
    o.count_fragments = true;
    o.double_sided = double_sided;
    Drawn d;
    rasterize_clip_space(v, idx, width, height, znear, o, d.vis, d.stats);
    return d;
}

// Pixels where the rasterizer's overdraw differs from the expectation; the first few are described.
int mismatches(const VisibilityBuffer& vis, const std::vector<int>& expected, int width, std::string* first = nullptr) {
    int bad = 0;
    for (size_t i = 0; i < expected.size(); ++i)
        if (int(vis.fragments.data[i]) != expected[i]) {
            if (first && bad < 4)
                *first += " (" + std::to_string(i % size_t(width)) + "," + std::to_string(i / size_t(width)) + "): got " +
                          std::to_string(vis.fragments.data[i]) + " want " + std::to_string(expected[i]);
            ++bad;
        }
    return bad;
}

P grid_point_from_ndc(double nx, double ny, int width, int height) {
    return {std::llround((nx * 0.5 + 0.5) * double(width) * double(kSub)), std::llround((0.5 - ny * 0.5) * double(height) * double(kSub))};
}

// One quad of the CTS fill-rule grid: centre (NDC), half-side (NDC, in x pixels), rotation. The
// rotation is an integer vector on the grid, so the square is exact; vertices 0..3 counter-clockwise
// in NDC; triangles (0,1,2) and (2,0,3), or (0,2,3) for basic_quad_reverse.
void add_cts_quad(GridMesh& m, double cx, double cy, double half, double angle, int width, int height, bool reverse,
                  std::mt19937* w_rng) {
    P c = grid_point_from_ndc(cx, cy, width, height);
    double half_px = half * 0.5 * width * double(kSub);
    int64_t ux = std::llround(half_px * std::cos(angle)), uy = std::llround(half_px * std::sin(angle));
    // NDC counter-clockwise is clockwise on the y-down screen: corners c - u - v, c + u - v, ...
    P q[4] = {{c.x - ux + uy, c.y - uy - ux}, {c.x + ux + uy, c.y + uy - ux}, {c.x + ux - uy, c.y + uy + ux}, {c.x - ux - uy, c.y - uy + ux}};
    std::uniform_real_distribution<float> wd(0.1f, 4.0f);
    uint32_t i[4];
    for (int k = 0; k < 4; ++k) i[k] = m.add(q[k], w_rng ? wd(*w_rng) : 1.0f);
    m.tri(i[0], i[1], i[2]);
    if (reverse) m.tri(i[0], i[2], i[3]);
    else m.tri(i[2], i[0], i[3]);
}

// fill_rules.basic_quad / basic_quad_reverse / projected at the CTS geometry: 256x256, a 4x4 grid
// of quads of side 0.15 (NDC), quad (row, col) rotated by (iter*16 + col*4 + row) / (iterations*16) * pi/2.
// Here 8 iterations instead of 2; the CTS checks overdraw <= 1, this checks every pixel exactly.
int run_cts_quad_grid(bool reverse, bool projected, int iterations) {
    const int size = 256;
    std::mt19937 rng(0xabcd);
    int cases = 0;
    for (int iter = 0; iter < iterations; ++iter) {
        GridMesh m;
        for (int row = 0; row < 4; ++row)
            for (int col = 0; col < 4; ++col) {
                double angle = double(iter * 16 + col * 4 + row) / double(iterations * 16) * kPi / 2;
                add_cts_quad(m, -0.6 + 0.4 * col, -0.6 + 0.4 * row, 0.075, angle, size, size, reverse, projected ? &rng : nullptr);
            }
        std::vector<int> want = m.expected(size, size);
        int inside = 0;
        for (int n : want) {
            EXPECT_LE(n, 1);
            inside += n;
        }
        Drawn d = draw_clip(m.clip(size, size), m.idx, size, size);
        std::string where;
        EXPECT_EQ(mismatches(d.vis, want, size, &where), 0) << "iteration " << iter << (reverse ? " reverse" : "") << where;
        EXPECT_GT(inside, 16 * 300);
        ++cases;
    }
    return cases;
}
// docs/testing.md's "1,298 CTS-style cases": each test below asserts that it ran its share, and the
// shares add up to the figure (ctest runs every test in its own process, so no global tally).
constexpr int kQuadGridCases = 8, kProjectedCases = 2 * 8, kClippedQuadCases = 15 * 3 * 2, kComplementarityCases = 60,
              kGuardBandCases = 156, kCullingCases = 720 + 240;
static_assert(2 * kQuadGridCases + kProjectedCases + kClippedQuadCases + kComplementarityCases + kGuardBandCases + kCullingCases == 1298,
              "docs/testing.md states 1,298 CTS-style cases");
}  // namespace

TEST(CtsFillRules, BasicQuadExact) { EXPECT_EQ(run_cts_quad_grid(false, false, 8), kQuadGridCases); }
TEST(CtsFillRules, BasicQuadReverseExact) { EXPECT_EQ(run_cts_quad_grid(true, false, 8), kQuadGridCases); }
TEST(CtsFillRules, ProjectedExact) {
    EXPECT_EQ(run_cts_quad_grid(false, true, 8) + run_cts_quad_grid(true, true, 8), kProjectedCases);
}

// fill_rules.clipped_full at its CTS geometry (64x64, a quad of side 2 centred on the screen,
// 15 rotations over pi/2) and clipped_partly (side 1 centred at (0.5, 0.5), partly off screen),
// each exact; and a quad of side 20 (every pixel exactly once). Random w too.
TEST(CtsFillRules, ClippedFullAndPartlyExact) {
    const int size = 64;
    std::mt19937 rng(99);
    int cases = 0;
    for (int iter = 0; iter < 15; ++iter) {
        double angle = double(iter) / 15.0 * kPi / 2;
        for (int shape = 0; shape < 3; ++shape)
            for (bool projected : {false, true}) {
                GridMesh m;
                double cx = shape == 1 ? 0.5 : 0.0, half = shape == 0 ? 1.0 : shape == 1 ? 0.5 : 10.0;
                add_cts_quad(m, cx, cx, half, angle, size, size, iter % 2 == 1, projected ? &rng : nullptr);
                std::vector<int> want = m.expected(size, size);
                Drawn d = draw_clip(m.clip(size, size), m.idx, size, size);
                std::string where;
                EXPECT_EQ(mismatches(d.vis, want, size, &where), 0) << "rotation " << iter << " shape " << shape << where;
                if (shape == 2) {
                    for (int n : want) ASSERT_EQ(n, 1);
                }
                ++cases;
            }
    }
    EXPECT_EQ(cases, kClippedQuadCases);
}

// clipping.complementarity, for the near plane: a wall x = X (view space) from behind the camera
// (z = -10) to z = 1000, split into triangles in several complementary ways, every split crossing
// the near plane. On screen the wall covers exactly the pixel columns whose centre lies beyond
// its far edge, the vertical line ndc_x = X / 1000; its other edges are far off screen. So each
// split covers exactly those columns, each pixel once. Floors (y = Y) likewise by rows.
TEST(CtsClipping, ComplementaryTrianglesAcrossTheNearPlaneCoverAnExactPixelCount) {
    const int width = 64, height = 48;
    const float znear = 0.01f;
    std::mt19937 rng(5);
    int cases = 0;
    for (int axis = 0; axis < 2; ++axis)
        for (float offset : {1.0f, -1.0f, 0.37f, -2.5f, 100.0f}) {
            // Corners (u, v) with u along the wall's free screen axis, v = depth.
            auto vertex = [&](float u, float z) {
                return axis == 0 ? ClipVertex{offset, u, z} : ClipVertex{u, offset, z};
            };
            const float us[2] = {-1e4f, 1e4f}, zs[2] = {-10.0f, 1000.0f};
            // Expected: pixel centres beyond ndc = offset / 1000 on that axis (fixed point as the
            // rasterizer snaps: the edge's screen coordinate rounded to 1/256 pixel).
            double edge_ndc = double(offset) / 1000.0;
            int64_t edge = axis == 0 ? std::llround((edge_ndc * 0.5 + 0.5) * width * double(kSub))
                                     : std::llround((0.5 - edge_ndc * 0.5) * height * double(kSub));
            int expected = 0;
            std::vector<int> want(size_t(width * height), 0);
            for (int y = 0; y < height; ++y)
                for (int x = 0; x < width; ++x) {
                    int64_t c = (axis == 0 ? x : y) * kSub + kSub / 2;
                    // Beyond the edge: right of it (axis 0, offset > 0) or left (offset < 0);
                    // below it (axis 1, offset < 0: ndc y negative is down) or above.
                    bool beyond = axis == 0 ? (offset > 0 ? c > edge : c < edge) : (offset > 0 ? c < edge : c > edge);
                    want[size_t(y * width + x)] = beyond ? 1 : 0;
                    expected += beyond ? 1 : 0;
                }
            for (int split = 0; split < 6; ++split) {
                std::vector<ClipVertex> v = {vertex(us[0], zs[0]), vertex(us[1], zs[0]), vertex(us[1], zs[1]), vertex(us[0], zs[1])};
                std::vector<uint32_t> idx;
                if (split == 0) idx = {0, 1, 2, 0, 2, 3};
                else if (split == 1) idx = {0, 1, 3, 1, 2, 3};
                else {
                    // A fan around an interior point, then (split > 2) extra points on the seams.
                    std::uniform_real_distribution<float> uu(-5e3f, 5e3f), zz(-5.0f, 900.0f);
                    v.push_back(vertex(uu(rng), zz(rng)));
                    idx = {0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4};
                    for (int extra = 3; extra <= split; ++extra) {
                        // Split the triangle (0, 1, 4) by a point on its edge 1-4 and its neighbour (1, 2, 4).
                        const ClipVertex& a = v[1];
                        const ClipVertex& b = v[4];
                        float t = 0.25f * float(extra - 2);
                        ClipVertex mid{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.w + t * (b.w - a.w)};
                        v.push_back(mid);
                        uint32_t m = uint32_t(v.size() - 1);
                        idx = {0, 1, m, 0, m, 4, 1, 2, m, m, 2, 4, 2, 3, 4, 3, 0, 4};
                    }
                }
                Drawn d = draw_clip(v, idx, width, height, CullMode::None, znear);
                std::string where;
                int covered = 0;
                for (uint32_t n : d.vis.fragments.data) covered += int(n);
                // The interior-point splits put seams at arbitrary clip-space points, not on the
                // grid: the union still covers the same pixels exactly once.
                EXPECT_EQ(mismatches(d.vis, want, width, &where), 0) << "axis " << axis << " offset " << offset << " split " << split << where;
                EXPECT_EQ(covered, expected);
                EXPECT_GT(d.stats.triangles_clipped, 0u);
                ++cases;
            }
        }
    std::printf("complementarity: %d cases\n", cases);
    EXPECT_EQ(cases, kComplementarityCases);
}

// The clipper's own exact-coverage cases. The CTS clipped_* cases above stay inside the 8192-pixel
// guard band, where nothing is clipped; these put vertices 10^4 to 10^6 pixels away, so every
// triangle is cut by the guard-band planes before it is snapped. The expected pixels are the
// unclipped triangles' exact top-left coverage on the 1/256-pixel grid (integer arithmetic,
// add_triangle_coverage), which clipping must not change on screen:
// - half screens: one edge of a huge triangle is the line x = X0 (or y = Y0) crossing the screen
//   and its other edges are ~10^4 pixels or more off screen, so it covers exactly the columns
//   whose centre is left (or right) of X0. X0 on a pixel centre exercises the top-left rule
//   through the clipper: the clipped ends of that edge are computed from its inside end, x + t *
//   (x' - x) with x' = x, so they stay exactly on the line (with w = 1);
// - strips: two huge triangles sharing a diagonal that crosses the screen, covering the columns
//   between X0 and X1: the diagonal's clipped ends are not on the grid, yet each pixel of the
//   strip is covered exactly once and none outside it (the clipper computes a shared edge's
//   point from the same inside end for both triangles);
// - projected: the same with a different w per vertex (clip x = ndc * w, so the clipped points
//   carry float rounding), with the lines 1/4 pixel from every centre.
namespace {
struct GuardBandCase {
    GridMesh mesh;
    std::string what;
};

// A huge triangle covering the part of the screen on one side of the vertical line at grid x0
// (left of it when `left`), its far vertices `far` pixels away; transposed for a horizontal line.
GridMesh half_screen(int64_t x0, bool left, bool vertical, int64_t far, int width, int height, float w_top, float w_bottom,
                     float w_apex) {
    const int64_t f = far * kSub;
    auto pt = [&](int64_t along, int64_t across) { return vertical ? P{across, along} : P{along, across}; };
    const int64_t mid = (vertical ? height : width) * kSub / 2;
    GridMesh m;
    uint32_t a = m.add(pt(-f, x0), w_top), b = m.add(pt((vertical ? height : width) * kSub + f, x0), w_bottom),
             c = m.add(pt(mid, left ? x0 - f : x0 + f), w_apex);
    m.tri(a, b, c);
    return m;
}

// Two huge triangles covering the vertical strip between grid x0 and x1, split along a diagonal.
GridMesh strip(int64_t x0, int64_t x1, int64_t far, int height, const float w[4]) {
    const int64_t f = far * kSub;
    GridMesh m;
    uint32_t a = m.add({x0, -f}, w[0]), b = m.add({x1, -f}, w[1]), c = m.add({x1, height * kSub + f}, w[2]),
             d = m.add({x0, height * kSub + f}, w[3]);
    m.tri(a, b, c);
    m.tri(a, c, d);
    return m;
}
}  // namespace

TEST(CtsClipping, GuardBandClippedTrianglesCoverExactlyTheirPixels) {
    const int width = 64, height = 48;
    std::mt19937 rng(8192);
    std::uniform_real_distribution<float> wd(0.25f, 4.0f);
    int cases = 0, on_centre_cases = 0;
    // Distances that are multiples of 96 pixels keep NDC coordinates integers (exact in float).
    for (int64_t far : {9600, 96000, 960000})
        for (bool projected : {false, true}) {
            // Line positions in grid units: on pixel centres and pixel edges (exact cases, w = 1
            // only) and a quarter pixel from every centre (all cases); the screen edges too.
            std::vector<int64_t> xs = {kSub / 4, 10 * kSub + 3 * kSub / 4, 31 * kSub + kSub / 4, 63 * kSub + 3 * kSub / 4};
            if (!projected)
                for (int64_t q : {int64_t(0), 20 * kSub + kSub / 2, 32 * kSub, 47 * kSub + kSub / 2, 64 * kSub}) xs.push_back(q);
            for (int64_t x0 : xs)
                for (bool vertical : {true, false})
                    for (bool left : {true, false}) {
                        if (!vertical && x0 > height * kSub) continue;
                        const float w[3] = {projected ? wd(rng) : 1.0f, projected ? wd(rng) : 1.0f, projected ? wd(rng) : 1.0f};
                        GridMesh m = half_screen(x0, left, vertical, far, width, height, w[0], w[1], w[2]);
                        if (left == vertical) std::swap(m.idx[1], m.idx[2]);  // both windings over the cases
                        const std::vector<int> want = m.expected(width, height);
                        Drawn d = draw_clip(m.clip(width, height), m.idx, width, height);
                        std::string where;
                        EXPECT_EQ(mismatches(d.vis, want, width, &where), 0)
                            << "half screen, line at " << double(x0) / kSub << (vertical ? " (x)" : " (y)") << (left ? " left" : " right")
                            << ", far " << far << (projected ? ", projected" : "") << where;
                        EXPECT_GT(d.stats.triangles_clipped, 0u) << "the case must reach the clipper";
                        // The analytic half screen, as a check on the test's own expectation.
                        int analytic = 0, covered = 0;
                        for (int y = 0; y < height; ++y)
                            for (int x = 0; x < width; ++x) {
                                const int64_t c = (vertical ? x : y) * kSub + kSub / 2;
                                // Centres on the line belong to the side it is a left or top
                                // edge of (top-left rule, y down): the side of larger x or y.
                                analytic += (left ? c < x0 : c > x0) || (c == x0 && !left) ? 1 : 0;
                                covered += want[size_t(y * width + x)];
                            }
                        EXPECT_EQ(covered, analytic) << "the test's expectation is not the half screen";
                        if (x0 % kSub == kSub / 2) ++on_centre_cases;
                        ++cases;
                    }
            // Strips with a diagonal seam through the clipper.
            for (auto [x0, x1] : {std::pair<int64_t, int64_t>{5 * kSub + kSub / 4, 40 * kSub + 3 * kSub / 4},
                                  {-3 * kSub, 70 * kSub}, {30 * kSub + kSub / 4, 31 * kSub + 3 * kSub / 4}}) {
                float w[4];
                for (float& x : w) x = projected ? wd(rng) : 1.0f;
                GridMesh m = strip(x0, x1, far, height, w);
                const std::vector<int> want = m.expected(width, height);
                for (int n : want) ASSERT_LE(n, 1);
                Drawn d = draw_clip(m.clip(width, height), m.idx, width, height);
                std::string where;
                EXPECT_EQ(mismatches(d.vis, want, width, &where), 0)
                    << "strip " << double(x0) / kSub << ".." << double(x1) / kSub << ", far " << far << (projected ? ", projected" : "") << where;
                EXPECT_GT(d.stats.triangles_clipped, 0u);
                ++cases;
            }
        }
    std::printf("guard-band clipping: %d exact cases (%d with pixel centres on the clipped edge)\n", cases, on_centre_cases);
    EXPECT_EQ(cases, kGuardBandCases);
}

// culling.{front,back}_{triangles,triangle_strip,triangle_fan}[_reverse]: 6 random vertices per
// case; strips and fans expanded with glTF's (= GL's) rules; "reverse" swaps which winding is the
// front face, emulated by mirroring the vertex order (the rasterizer's front face is glTF's,
// counter-clockwise). The survivors' exact coverage is summed per pixel. culling.both (CullMode::
// FrontAndBack) likewise, 240 cases.
TEST(CtsCulling, FrontBackNoneForListsStripsAndFansBothWindings) {
    const int size = 64;
    std::mt19937 rng(543210);
    std::uniform_int_distribution<int64_t> coord(-8 * kSub, (size + 8) * kSub);
    int cases = 0;
    for (int iter = 0; iter < 40; ++iter)
        for (int prim = 0; prim < 3; ++prim)
            for (bool reverse : {false, true})
                for (CullMode cull : {CullMode::None, CullMode::Back, CullMode::Front}) {
                    GridMesh m;
                    std::vector<uint32_t> v;
                    for (int k = 0; k < 6; ++k) v.push_back(m.add({coord(rng), coord(rng)}, float(k % 3 + 1) * 0.5f));
                    if (reverse) std::reverse(v.begin(), v.end());
                    if (prim == 0) {
                        m.tri(v[0], v[1], v[2]);
                        m.tri(v[3], v[4], v[5]);
                    } else if (prim == 1) {
                        for (size_t i = 2; i < v.size(); ++i)
                            if (i % 2 == 0) m.tri(v[i - 2], v[i - 1], v[i]);
                            else m.tri(v[i - 1], v[i - 2], v[i]);
                    } else {
                        for (size_t i = 2; i < v.size(); ++i) m.tri(v[0], v[i - 1], v[i]);
                    }
                    // Expected survivors from the exact grid area: NDC counter-clockwise = negative
                    // orient() on the y-down screen = front.
                    GridMesh kept = m;
                    kept.idx.clear();
                    size_t culled = 0;
                    for (size_t t = 0; t < m.idx.size(); t += 3) {
                        int64_t o = orient(m.p[m.idx[t]], m.p[m.idx[t + 1]], m.p[m.idx[t + 2]]);
                        bool front = o < 0;
                        bool drop = (cull == CullMode::Back && !front) || (cull == CullMode::Front && front);
                        if (drop && o != 0) ++culled;
                        if (!drop) kept.idx.insert(kept.idx.end(), {m.idx[t], m.idx[t + 1], m.idx[t + 2]});
                    }
                    Drawn d = draw_clip(m.clip(size, size), m.idx, size, size, cull);
                    std::string where;
                    EXPECT_EQ(mismatches(d.vis, kept.expected(size, size), size, &where), 0)
                        << "iter " << iter << " prim " << prim << " reverse " << reverse << " cull " << int(cull) << where;
                    EXPECT_EQ(d.stats.triangles_culled, culled);
                    ++cases;
                }
    // culling.both: front and back culled, so lists, strips and fans in both windings draw nothing,
    // and every triangle with an area counts as culled (a separate generator, so that the cases
    // above keep their vertices).
    std::mt19937 rng_both(654321);
    for (int iter = 0; iter < 40; ++iter)
        for (int prim = 0; prim < 3; ++prim)
            for (bool reverse : {false, true}) {
                GridMesh m;
                std::vector<uint32_t> v;
                for (int k = 0; k < 6; ++k) v.push_back(m.add({coord(rng_both), coord(rng_both)}, float(k % 3 + 1) * 0.5f));
                if (reverse) std::reverse(v.begin(), v.end());
                for (size_t i = 2; i < v.size(); ++i) {
                    if (prim == 0 && i % 3 != 2) continue;
                    if (prim == 0) m.tri(v[i - 2], v[i - 1], v[i]);
                    else if (prim == 1) i % 2 == 0 ? m.tri(v[i - 2], v[i - 1], v[i]) : m.tri(v[i - 1], v[i - 2], v[i]);
                    else m.tri(v[0], v[i - 1], v[i]);
                }
                size_t with_area = 0;
                for (size_t t = 0; t < m.idx.size(); t += 3) with_area += orient(m.p[m.idx[t]], m.p[m.idx[t + 1]], m.p[m.idx[t + 2]]) != 0;
                Drawn d = draw_clip(m.clip(size, size), m.idx, size, size, CullMode::FrontAndBack);
                EXPECT_EQ(std::accumulate(d.vis.fragments.data.begin(), d.vis.fragments.data.end(), 0u), 0u)
                    << "front-and-back, iter " << iter << " prim " << prim << " reverse " << reverse;
                EXPECT_EQ(d.stats.triangles_culled, with_area);
                ++cases;
            }
    // Double-sided triangles are never culled, and their back faces are flagged.
    GridMesh m;
    m.tri(m.add({8 * kSub, 8 * kSub}), m.add({40 * kSub, 10 * kSub}), m.add({20 * kSub, 50 * kSub}));  // orient > 0: back
    std::vector<uint8_t> ds = {1};
    for (CullMode cull : {CullMode::Back, CullMode::Front, CullMode::FrontAndBack}) {
        Drawn d = draw_clip(m.clip(size, size), m.idx, size, size, cull, 1e-4f, &ds);
        EXPECT_EQ(mismatches(d.vis, m.expected(size, size), size), 0);
        for (size_t i = 0; i < d.vis.fragments.data.size(); ++i)
            if (d.vis.fragments.data[i]) {
                EXPECT_EQ(d.vis.back_facing.data[i], 1u);
            }
    }
    std::printf("culling: %d cases\n", cases);
    EXPECT_EQ(cases, kCullingCases);
}

// A wall crossing the near plane is culled or drawn as a whole: the clipper's pieces keep the
// original winding (a clipped triangle never half survives).
TEST(CtsCulling, ClippedPiecesKeepTheTrianglesWinding) {
    const int width = 64, height = 48;
    std::vector<ClipVertex> v = {{-1e4f, -1, -10}, {1e4f, -1, -10}, {1e4f, -1, 1000}, {-1e4f, -1, 1000}};
    std::vector<uint32_t> ccw = {0, 1, 2, 0, 2, 3};  // a floor seen from above: counter-clockwise in NDC
    std::vector<uint32_t> cw = {0, 2, 1, 0, 3, 2};
    Drawn front = draw_clip(v, ccw, width, height, CullMode::Back, 0.01f);
    Drawn back = draw_clip(v, cw, width, height, CullMode::Back, 0.01f);
    Drawn none = draw_clip(v, cw, width, height, CullMode::None, 0.01f);
    EXPECT_EQ(front.vis.fragments.data, none.vis.fragments.data);
    EXPECT_GT(std::accumulate(front.vis.fragments.data.begin(), front.vis.fragments.data.end(), 0u), 500u);
    EXPECT_EQ(std::accumulate(back.vis.fragments.data.begin(), back.vis.fragments.data.end(), 0u), 0u);
    EXPECT_GT(back.stats.triangles_culled, 0u);
    Drawn front_culled = draw_clip(v, ccw, width, height, CullMode::Front, 0.01f);
    EXPECT_EQ(std::accumulate(front_culled.vis.fragments.data.begin(), front_culled.vis.fragments.data.end(), 0u), 0u);
}

// interpolation.projected after clipping: a triangle crossing the near plane keeps the
// perspective-correct barycentrics of the original triangle (clipped vertices carry them), well
// within 2e-4, the bound of an unclipped triangle (test_rasterizer): to 1e-6 (measured 3.8e-8). The clipped vertex on the near
// plane (1/w = 20) projects ~700 pixels off screen, where snapping to 1/256 pixel moves it by up
// to 1/512 pixel, a screen-space weight error of ~2e-6 that its 1/w, 100 times the on-screen 1/w,
// amplifies to ~2e-4: so a clipped triangle's barycentrics are interpolated from the unsnapped
// positions (raster_tiles.h, clipped_barycentrics; they measured 3.6e-4 from the snapped ones).
// Its 1/w still comes from the snapped edge functions, as the depth test's must: 5e-4.
TEST(CtsInterpolation, ClippedTriangleKeepsExactPerspectiveBarycentrics) {
    const int width = 80, height = 60;
    // View space; clip x = v.x, y = v.y, w = v.z (90-degree fov). Vertex 0 is behind the camera.
    const glm::dvec3 p[3] = {{-1.0, -1.5, -2.0}, {6.0, -1.0, 9.0}, {-3.0, 2.5, 5.0}};
    std::vector<ClipVertex> v;
    for (auto& q : p) v.push_back({float(q.x), float(q.y), float(q.z)});
    Drawn d = draw_clip(v, {0, 1, 2}, width, height, CullMode::None, 0.05f);
    EXPECT_GE(d.stats.triangles_clipped, 1u);
    glm::dvec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
    int checked = 0;
    double max_err = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            if (d.vis.triangle.at(x, y) == kNoTriangle) continue;
            glm::dvec3 dir((x + 0.5) / (width / 2.0) - 1.0, 1.0 - (y + 0.5) / (height / 2.0), 1.0);
            double t = glm::dot(n, p[0]) / glm::dot(n, dir);
            glm::dmat3 M(p[1] - p[0], p[2] - p[0], n);
            glm::dvec3 sol = glm::inverse(M) * (dir * t - p[0]);
            ASSERT_GE(t, 0.05 * (1 - 1e-6)) << "drawn in front of the near plane at " << x << "," << y;
            max_err = std::max({max_err, std::abs(d.vis.b1.at(x, y) - sol.x), std::abs(d.vis.b2.at(x, y) - sol.y)});
            EXPECT_NEAR(d.vis.b1.at(x, y), sol.x, 1e-6) << x << "," << y;
            EXPECT_NEAR(d.vis.b2.at(x, y), sol.y, 1e-6) << x << "," << y;
            EXPECT_NEAR(1.0 / d.vis.inv_w.at(x, y), t, 5e-4 * t) << x << "," << y;
            ++checked;
        }
    EXPECT_GT(checked, 500);
    std::printf("clipped interpolation: %d pixels, max barycentric error %.3g\n", checked, max_err);
}

namespace {
// One random mesh of the randomised suite: a convex polygon (3..10 hull points, from sub-pixel to
// thousands of pixels across, placed anywhere within the guard band), triangulated by inserting
// interior points and points exactly on edges (slivers and T-free splits), plus zero-area
// triangles; vertices sometimes exactly on pixel centres or on 64-pixel tile boundaries; w per
// vertex 1, random in [0.1, 4] or within 1% of the near plane (1e-4).
struct RandomMesh {
    GridMesh mesh;
    std::vector<P> hull;
    int width = 0, height = 0;
    int zero_area = 0;
};

P snap_special(P q, std::mt19937& rng) {
    switch (rng() % 8) {
        case 0: return {(q.x / kSub) * kSub + kSub / 2, (q.y / kSub) * kSub + kSub / 2};  // on a pixel centre
        case 1: return {((q.x + 32 * kSub) / (64 * kSub)) * 64 * kSub, q.y};            // on a tile boundary column
        case 2: return {q.x, ((q.y + 32 * kSub) / (64 * kSub)) * 64 * kSub};            // on a tile boundary row
        case 3: return {(q.x / kSub) * kSub, (q.y / kSub) * kSub};                      // on a pixel corner
        default: return q;
    }
}

RandomMesh make_random_mesh(std::mt19937& rng) {
    RandomMesh r;
    std::uniform_int_distribution<int> size(32, 96);
    r.width = size(rng);
    r.height = size(rng);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const int64_t lo_x = -4000 * kSub, hi_x = (r.width + 4000) * kSub, lo_y = -4000 * kSub, hi_y = (r.height + 4000) * kSub;
    auto clamp_point = [&](P q) { return P{std::clamp(q.x, lo_x, hi_x), std::clamp(q.y, lo_y, hi_y)}; };
    // Size: log-uniform radius from 0.2 pixels to 3000 pixels; centre on or near the screen.
    double radius = 0.2 * std::pow(15000.0, u01(rng)) * double(kSub);
    double cx = (u01(rng) * 1.6 - 0.3) * r.width * kSub, cy = (u01(rng) * 1.6 - 0.3) * r.height * kSub;
    int n = 3 + int(rng() % 8);
    std::vector<P> pts;
    double squash = u01(rng) < 0.2 ? 0.01 + 0.05 * u01(rng) : 1.0;  // slivers: a flattened polygon
    double rot = u01(rng) * 2 * kPi;
    for (int i = 0; i < n; ++i) {
        double a = u01(rng) * 2 * kPi, s = 0.5 + 0.5 * u01(rng);
        double x = std::cos(a) * s * radius, y = std::sin(a) * s * radius * squash;
        P q{std::llround(cx + x * std::cos(rot) - y * std::sin(rot)), std::llround(cy + x * std::sin(rot) + y * std::cos(rot))};
        pts.push_back(clamp_point(snap_special(q, rng)));
    }
    r.hull = convex_hull(pts);
    GridMesh& m = r.mesh;
    std::uniform_real_distribution<float> wd(0.1f, 4.0f), wnear(1.0e-4f, 1.01e-4f);
    auto pick_w = [&]() {
        unsigned k = rng() % 10;
        return k < 4 ? 1.0f : k < 8 ? wd(rng) : wnear(rng);
    };
    if (r.hull.empty()) {
        // Every point collinear or equal: the "mesh" is zero-area triangles only.
        for (size_t i = 2; i < pts.size(); ++i) m.tri(m.add(pts[0], pick_w()), m.add(pts[i - 1], pick_w()), m.add(pts[i], pick_w()));
        r.zero_area = int(m.idx.size() / 3);
        return r;
    }
    // Fan from hull vertex 0, then insert points.
    std::vector<uint32_t> hv;
    for (P q : r.hull) hv.push_back(m.add(q, pick_w()));
    for (size_t i = 2; i < hv.size(); ++i) m.tri(hv[0], hv[i - 1], hv[i]);
    int64_t bx0 = r.hull[0].x, bx1 = bx0, by0 = r.hull[0].y, by1 = by0;
    for (P q : r.hull) bx0 = std::min(bx0, q.x), bx1 = std::max(bx1, q.x), by0 = std::min(by0, q.y), by1 = std::max(by1, q.y);
    int inserts = int(rng() % 14);
    for (int k = 0; k < inserts; ++k) {
        P q;
        if (rng() % 3 == 0) {
            // A lattice point exactly on an edge of a random triangle (if the edge has one).
            size_t t = (rng() % (m.idx.size() / 3)) * 3;
            int e = int(rng() % 3);
            P a = m.p[m.idx[t + size_t(e)]], b = m.p[m.idx[t + size_t((e + 1) % 3)]];
            int64_t g = std::gcd(std::abs(b.x - a.x), std::abs(b.y - a.y));
            if (g < 2) continue;
            int64_t s = 1 + int64_t(rng() % uint64_t(g - 1));
            q = {a.x + (b.x - a.x) / g * s, a.y + (b.y - a.y) / g * s};
            if (rng() % 2) {  // or one sub-pixel step off it: a sliver
                q.x += (rng() % 3) - 1;
                q.y += (rng() % 3) - 1;
            }
        } else {
            q = snap_special({bx0 + int64_t(u01(rng) * double(bx1 - bx0)), by0 + int64_t(u01(rng) * double(by1 - by0))}, rng);
        }
        // Locate q: strictly inside one triangle, or on an edge of one or two, or at a vertex (skip).
        std::vector<std::pair<size_t, int>> hits;  // (triangle, -1 inside | edge k on which q lies)
        bool at_vertex = false;
        for (size_t t = 0; t < m.idx.size(); t += 3) {
            P a = m.p[m.idx[t]], b = m.p[m.idx[t + 1]], c = m.p[m.idx[t + 2]];
            int64_t o = orient(a, b, c);
            if (o == 0) continue;  // a zero-area triangle added below
            int64_t s = o > 0 ? 1 : -1;
            int64_t e[3] = {s * orient(a, b, q), s * orient(b, c, q), s * orient(c, a, q)};
            if (e[0] < 0 || e[1] < 0 || e[2] < 0) continue;
            int zeros = (e[0] == 0) + (e[1] == 0) + (e[2] == 0);
            if (zeros >= 2) at_vertex = true;
            else hits.push_back({t, zeros == 0 ? -1 : e[0] == 0 ? 0 : e[1] == 0 ? 1 : 2});
        }
        if (at_vertex || hits.empty()) continue;
        uint32_t qi = m.add(q, pick_w());
        for (auto [t, edge] : hits) {
            uint32_t i[3] = {m.idx[t], m.idx[t + 1], m.idx[t + 2]};
            if (edge < 0) {
                m.idx[t + 2] = qi;  // (a, b, q), (b, c, q), (c, a, q)
                m.tri(i[1], i[2], qi);
                m.tri(i[2], i[0], qi);
            } else {  // q on edge (i[edge], i[edge+1]): two triangles with the opposite vertex
                uint32_t a = i[edge], b = i[(edge + 1) % 3], c = i[(edge + 2) % 3];
                m.idx[t] = a, m.idx[t + 1] = qi, m.idx[t + 2] = c;
                m.tri(qi, b, c);
            }
        }
    }
    // Zero-area triangles on the mesh's own edges (a, midpoint-ish, b) and repeated vertices.
    int degenerate = int(rng() % 3);
    for (int k = 0; k < degenerate; ++k) {
        size_t t = (rng() % (m.idx.size() / 3)) * 3;
        uint32_t a = m.idx[t], b = m.idx[t + 1];
        if (rng() % 2) m.tri(a, b, a);
        else m.tri(a, b, m.add(m.p[a], pick_w()));  // same point, different w: still zero area
        ++r.zero_area;
    }
    // Random winding per triangle and random order (culling is off).
    size_t tris = m.idx.size() / 3;
    for (size_t t = 0; t < tris; ++t)
        if (rng() % 2) std::swap(m.idx[3 * t + 1], m.idx[3 * t + 2]);
    for (size_t t = tris; t > 1; --t) {
        size_t j = rng() % t;
        for (int k = 0; k < 3; ++k) std::swap(m.idx[3 * (t - 1) + size_t(k)], m.idx[3 * j + size_t(k)]);
    }
    return r;
}
}  // namespace

// At least 10,000 random meshes, each with the exact overdraw of every pixel: exactly the
// polygon's own top-left coverage (so 1 inside, 0 outside: no crack, no double hit), equal to the
// sum of each triangle's exact coverage; zero-area triangles produce nothing.
TEST(RandomMeshes, ExactOverdrawForEveryPixelOfTenThousandMeshes) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    std::mt19937 rng(20240607);
    const int kMeshes = 10000;
    uint64_t pixels = 0, covered = 0, triangles = 0, zero_area = 0, clipped = 0;
    int failed = 0, degenerate_meshes = 0, near_plane_vertices = 0, offscreen = 0;
    for (int k = 0; k < kMeshes; ++k) {
        RandomMesh r = make_random_mesh(rng);
        const GridMesh& m = r.mesh;
        std::vector<int> union_cov(size_t(r.width) * size_t(r.height), 0);
        add_polygon_coverage(r.hull, r.width, r.height, union_cov);
        std::vector<int> want = m.expected(r.width, r.height);
        // The test's own theorem: the triangles' coverages sum to the polygon's.
        ASSERT_EQ(want, union_cov) << "mesh " << k << ": the test's triangulation is not a partition";
        Drawn d = draw_clip(m.clip(r.width, r.height), m.idx, r.width, r.height);
        std::string where;
        int bad = mismatches(d.vis, want, r.width, &where);
        if (bad) {
            ++failed;
            if (failed <= 5)
                ADD_FAILURE() << "mesh " << k << " (" << r.width << "x" << r.height << ", " << m.idx.size() / 3 << " triangles, hull "
                              << r.hull.size() << "): " << bad << " pixels wrong" << where;
        }
        pixels += want.size();
        for (int n : want) covered += uint64_t(n);
        triangles += m.idx.size() / 3;
        zero_area += uint64_t(r.zero_area);
        degenerate_meshes += r.hull.empty() ? 1 : 0;
        for (float w : m.w) near_plane_vertices += w < 2e-4f ? 1 : 0;
        for (P q : m.p) offscreen += (q.x < 0 || q.y < 0 || q.x > r.width * kSub || q.y > r.height * kSub) ? 1 : 0;
        clipped += d.stats.triangles_clipped;
    }
    EXPECT_EQ(failed, 0);
    EXPECT_EQ(clipped, 0u) << "every vertex is inside the guard band and in front of the near plane";
    std::printf("random meshes: %d meshes, %llu triangles (%llu zero-area, %d all-degenerate meshes), %llu pixels checked, %llu covered, "
                "%d vertices within 1%% of the near plane, %d off screen; %d meshes wrong\n",
                kMeshes, (unsigned long long)triangles, (unsigned long long)zero_area, degenerate_meshes, (unsigned long long)pixels,
                (unsigned long long)covered, near_plane_vertices, offscreen, failed);
    // The figures docs/testing.md states for this suite: the generator is seeded and its
    // distributions are libstdc++'s, so they are exact, and a change to the generator must update them.
    EXPECT_EQ(triangles, 87460u);
    EXPECT_EQ(zero_area, 10084u);
    EXPECT_EQ(pixels, 41013805u);
    EXPECT_EQ(near_plane_vertices, 15698);
}

// Meshes far beyond the guard band (vertices up to 10^6 pixels away) get clipped; the snapped
// clipped vertices are not on the test's grid, so pixels within 1/8 pixel (plus 2e-7 of the
// vertices' distance, float's precision) of the hull's edges are not judged. Everywhere else the overdraw is exact; and nowhere twice.
TEST(RandomMeshes, GuardBandClippedMeshesStayWatertight) {
    std::mt19937 rng(77);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    int judged = 0, skipped = 0;
    for (int k = 0; k < 300; ++k) {
        const int width = 48 + int(rng() % 32), height = 40 + int(rng() % 32);
        // A convex polygon of 3..8 points on a circle of radius up to 10^6 pixels whose boundary
        // passes near the screen.
        double radius = std::pow(10.0, 3.0 + 3.0 * u01(rng)) * kSub;
        double a0 = u01(rng) * 2 * kPi;
        double cx = width * kSub / 2.0 + std::cos(a0) * (radius + (u01(rng) - 0.5) * width * kSub);
        double cy = height * kSub / 2.0 + std::sin(a0) * (radius + (u01(rng) - 0.5) * height * kSub);
        std::vector<P> pts;
        int n = 3 + int(rng() % 6);
        for (int i = 0; i < n; ++i) {
            double a = a0 + kPi + (u01(rng) - 0.5) * 1.5;
            pts.push_back({std::llround(cx + std::cos(a) * radius), std::llround(cy + std::sin(a) * radius)});
        }
        std::vector<P> hull = convex_hull(pts);
        if (hull.empty()) continue;
        GridMesh m;
        std::vector<uint32_t> hv;
        for (P q : hull) hv.push_back(m.add(q, rng() % 2 ? 1.0f : 0.5f + float(u01(rng))));
        P centre{0, 0};
        for (P q : hull) centre.x += q.x / int64_t(hull.size()), centre.y += q.y / int64_t(hull.size());
        uint32_t ci = m.add(centre, 1.0f);
        for (size_t i = 0; i < hv.size(); ++i) m.tri(ci, hv[i], hv[(i + 1) % hv.size()]);
        std::vector<int> want(size_t(width * height), 0);
        add_polygon_coverage(hull, width, height, want);
        // Float clip coordinates hold a vertex 10^6 pixels away to ~1e-7 of that distance.
        double far = 0;
        for (P q : hull) far = std::max({far, std::abs(double(q.x)), std::abs(double(q.y))});
        const double margin = kSub / 8.0 + 2e-7 * far;
        Drawn d = draw_clip(m.clip(width, height), m.idx, width, height);
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                uint32_t got = d.vis.fragments.at(x, y);
                ASSERT_LE(got, 1u) << "mesh " << k << " pixel " << x << "," << y;
                double px = (x + 0.5) * kSub, py = (y + 0.5) * kSub, nearest = 1e300;
                for (size_t i = 0; i < hull.size(); ++i) {
                    P a = hull[i], b = hull[(i + 1) % hull.size()];
                    double len = std::hypot(double(b.x - a.x), double(b.y - a.y));
                    nearest = std::min(nearest, std::abs(double(orient(a, b, {int64_t(px), int64_t(py)}))) / len);
                }
                if (nearest < margin) {
                    ++skipped;
                    continue;
                }
                ++judged;
                EXPECT_EQ(int(got), want[size_t(y * width + x)]) << "mesh " << k << " pixel " << x << "," << y;
            }
    }
    std::printf("guard-band meshes: %d pixels judged exactly, %d within 1/8 pixel of a clipped edge skipped\n", judged, skipped);
    EXPECT_GT(judged, 300 * 1000);
}

// Depth: two parallel planes a distance s apart, both tilted 30 degrees to the view axis and
// covering the whole screen, at distance d. The near one must win every pixel whichever is drawn
// first (1/w depth, greater wins, ties to the first drawn). Measured: the largest ratio d/s that
// still resolves (printed); the test holds the documented bound (docs/conventions.md, "Depth").
namespace {
// Pixels where the far plane shows, drawing far first and near first, at ratio d/s (s = 1).
int z_fights(double ratio, int width, int height) {
    const glm::dvec3 n(0.0, std::sin(kPi / 6), std::cos(kPi / 6));  // plane n.p = d
    int bad = 0;
    for (bool far_first : {true, false}) {
        std::vector<ClipVertex> v;
        for (double dist : {far_first ? ratio + 1.0 : ratio, far_first ? ratio : ratio + 1.0})
            for (auto [sx, sy] : std::initializer_list<std::pair<double, double>>{{-1.1, -1.1}, {1.1, -1.1}, {1.1, 1.1}, {-1.1, 1.1}}) {
                glm::dvec3 dir(sx, sy, 1.0);
                double t = dist / glm::dot(n, dir);
                v.push_back({float(dir.x * t), float(dir.y * t), float(dir.z * t)});
            }
        std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
        Drawn d = draw_clip(v, idx, width, height, CullMode::None, 1e-3f);
        uint32_t far_tri = far_first ? 0 : 2;
        for (uint32_t t : d.vis.triangle.data) bad += (t == kNoTriangle || t / 2 == far_tri / 2) ? 1 : 0;
    }
    return bad;
}
}  // namespace

TEST(Depth, ParallelPlanesResolveWithoutZFightingUpToTheDocumentedRatio) {
    const int width = 128, height = 96;
    double limit = 0;
    for (int k = 1; k <= 26; ++k) {
        double ratio = std::ldexp(1.0, k);
        if (z_fights(ratio, width, height) > 0) break;
        limit = ratio;
    }
    std::printf("parallel planes resolve without z-fighting up to d/s = 2^%d = %.0f (first failure at 2x that)\n",
                int(std::log2(limit)), limit);
    // Documented in docs/conventions.md ("Depth") and docs/testing.md: d/s up to at least 2^22 resolves on
    // every pixel. Better precision is not a failure, so where it starts to z-fight is only printed.
    EXPECT_EQ(z_fights(std::ldexp(1.0, 22), width, height), 0);
    EXPECT_GE(limit, std::ldexp(1.0, 22));
}

// Precision: builtin:colonnade moved 10^6 units from the origin (every position, light and camera)
// gives the same AO as at the origin, for every method, bit for bit (docs/testing.md): the
// rasterizer subtracts the eye in double before anything is float (ARCHITECTURE.md, "World"), the
// ray-traced reference builds its BVH around the eye, and the noise patterns are a pure function
// of the pixel. So every AO plane the method writes, and the beauty image, must be equal word for
// word; the mean and largest difference are printed to show by how much it fails if it does.
namespace {
template <class PlaneA, class PlaneB>
size_t differing_words(const PlaneA& a, const PlaneB& b) {
    if (a.data.size() != b.data.size()) return std::max(a.data.size(), b.data.size());
    size_t n = 0;
    for (size_t i = 0; i < a.data.size(); ++i) n += std::memcmp(&a.data[i], &b.data[i], sizeof a.data[i]) != 0 ? 1 : 0;
    return n;
}
}  // namespace

TEST(Precision, AoAMillionUnitsFromTheOriginMatchesTheOrigin) {
    Scene near = load_scene("builtin:colonnade");
    Scene far = near;
    const dvec3 offset(1e6, 2e5, -1e6);
    for (dvec3& q : far.positions) q += offset;
    for (Light& l : far.lights) l.position += offset;
    for (Camera& c : far.cameras) c.position += offset;
    for (AoMethod m : {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo, AoMethod::Raytraced}) {
        FrameSettings s;
        s.width = 160;
        s.height = 112;
        s.buffers = {"AO"};
        s.ao.method = m;
        s.ao.samples = 16;
        auto a = std::make_unique<Frame>(near, s);
        auto b = std::make_unique<Frame>(far, s);
        a->render();
        b->render();
        double sum = 0, max_diff = 0;
        size_t n = a->ao.ao.data.size();
        for (size_t i = 0; i < n; ++i) {
            double diff = std::abs(double(a->ao.ao.data[i]) - double(b->ao.ao.data[i]));
            sum += diff;
            max_diff = std::max(max_diff, diff);
        }
        std::printf("AO at 10^6 units, %s: mean |difference| %.2e, max %.2e\n", ao_method_name(m), sum / double(n), max_diff);
        const char* name = ao_method_name(m);
        ASSERT_GT(n, 0u) << name;
        EXPECT_EQ(differing_words(a->ao.ao, b->ao.ao), 0u) << name << ": AO";
        EXPECT_EQ(differing_words(a->ao.ao_raw, b->ao.ao_raw), 0u) << name << ": AO.raw";
        EXPECT_EQ(differing_words(a->ao_stderr, b->ao_stderr), 0u) << name << ": AO.stderr";
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(differing_words(a->ao.ssdo_direct[k], b->ao.ssdo_direct[k]), 0u) << name << ": SSDO.direct";
            EXPECT_EQ(differing_words(a->ao.ssdo_indirect[k], b->ao.ssdo_indirect[k]), 0u) << name << ": SSDO.indirect";
            EXPECT_EQ(differing_words(a->beauty[k], b->beauty[k]), 0u) << name << ": beauty";
        }
    }
}

// Bad input through the loader itself (test_gltf_validator runs the validator alone): every
// Khronos validator case with errors is refused by load_scene with an Error naming the file, and
// every case without errors loads (what tinygltf 2.7 refuses is normalised first,
// scene/gltf_normalise.cpp).
TEST(BadInput, LoaderRefusesAndAcceptsTheValidatorCasesLikeTheValidator) {
    OBSCURA_REQUIRE_SHARED();
    const std::filesystem::path root = std::filesystem::path(obscura::testing::shared_dir()) / "scenes" / "invalid" / "validator";
    OBSCURA_REQUIRE_SHARED_PATH(root / "INDEX.md");
    int refused = 0, accepted = 0, valid = 0, invalid = 0;
    for (const obscura::testing::ValidatorCase& row : obscura::testing::read_validator_index(root / "INDEX.md")) {
        const std::string path = (root / row.file).string();
        (row.errors > 0 ? invalid : valid)++;
        try {
            Scene scene = load_scene(path);
            EXPECT_EQ(row.errors, 0) << row.file << " has " << row.errors << " error(s) but loaded";
            if (row.errors == 0) ++accepted;
        } catch (const Error& e) {
            const std::string what = e.what();
            EXPECT_GT(row.errors, 0) << row.file << " is valid but was refused: " << what;
            EXPECT_NE(what.find(path + ": "), std::string::npos) << what;
            if (row.errors > 0) ++refused;
        } catch (const std::exception& e) {
            ADD_FAILURE() << row.file << ": not an obscura::Error: " << e.what();
        }
    }
    std::printf("validator files through load_scene: %d of %d with errors refused, %d of %d without errors accepted\n", refused, invalid,
                accepted, valid);
    EXPECT_EQ(refused, invalid);
    EXPECT_EQ(accepted, valid);
    EXPECT_GT(refused + accepted, 100);
    // docs/testing.md: "164 with errors refused, all 99 without errors loaded". A corpus or
    // loader change that moves them must update docs/testing.md too.
    EXPECT_EQ(refused, 164);
    EXPECT_EQ(accepted, 99);
}


