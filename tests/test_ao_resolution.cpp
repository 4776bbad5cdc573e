// Lower-resolution AO (--ao-resolution, ssao/resolution.cpp) against what must hold exactly (the
// full resolution is the pass as before; an open plane reads 0; the upsampler keeps constants and
// does not cross depth steps) and against the floor/wall closed form of test_ssao.cpp.
//
// The G-buffers are ray cast through the pixel centres of a View in double (ao_test_support.h, as
// in test_ssao.cpp): planes only, which is all these cases need.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "frame/frame.h"
#include "frame/frame_internal.h"
#include "gbuffer/gbuffer.h"
#include "scene/scene.h"
#include "ssao/ssao.h"
#include "ao_test_support.h"

namespace obscura {
namespace {

// The synthetic G-buffers (look_at, render, floor_plane) and the wall closed form.
using namespace obscura::testing;
Prim plane_prim(dvec3 point, dvec3 normal) { return {Prim::Plane, point, normal}; }

struct LowRun {
    AoOutput out;
    AoStats stats;
    GBuffer low_gb;
    AoOutput low_out;
    AoLowResolution low;
};
void run(const Synthetic& s, AoMethod m, int samples, float radius, int k, LowRun& r) {
    AoSettings st;
    st.method = m; st.samples = samples; st.radius = radius; st.resolution = k;
    AoInputs in;
    r.low.gb = &r.low_gb;
    r.low.out = &r.low_out;
    if (k == 1)  // full: the frame runs the plain stages and no low-resolution planes
        compute_screen_space_ao(st, s.view, s.gb, in, r.out, r.stats);
    else
        frame_detail::low_resolution_ao(st, s.view, s.gb, in, r.low, r.out, r.stats);
}

const auto& kMethods = kScreenSpaceMethods;

TEST(AoResolution, ParseAndName) {
    EXPECT_EQ(parse_ao_resolution("full"), 1);
    EXPECT_EQ(parse_ao_resolution("half"), 2);
    EXPECT_EQ(parse_ao_resolution("quarter"), 4);
    for (int k : {1, 2, 4}) EXPECT_EQ(parse_ao_resolution(ao_resolution_name(k)), k);
    EXPECT_THROW(parse_ao_resolution("third"), Error);
    EXPECT_EQ(AoSettings{}.resolution, 1) << "the default is full";
}

TEST(AoResolution, LowViewKeepsTheEyeAndFieldOfView) {
    const View v = look_at({0, 3, 4}, {0, 0, 0}, 270, 135);
    for (int k : {2, 4}) {
        const View l = low_resolution_view(v, k);
        EXPECT_EQ(l.width, (270 + k - 1) / k);
        EXPECT_EQ(l.height, (135 + k - 1) / k);
        EXPECT_EQ(l.tan_half_x, v.tan_half_x);
        EXPECT_EQ(l.tan_half_y, v.tan_half_y);
        EXPECT_EQ(l.eye, v.eye);
        // A world length covers k times fewer pixels (exactly, where k divides the height).
        if (135 % k == 0) EXPECT_FLOAT_EQ(l.pixels_per_unit(2.f) * float(k), v.pixels_per_unit(2.f));
    }
}

// (1) full is the pass as it always was, bit for bit, through a Frame (the stages' API has no
// low-resolution entry point: the frame composes them, frame_detail::low_resolution_ao).
TEST(AoResolution, FullIsBitIdenticalToNoOption) {
    const Scene scene = load_scene("builtin:cornell");
    FrameSettings fs;
    fs.width = 96; fs.height = 64;
    fs.ao.method = AoMethod::Gtao;
    fs.buffers = {"AO", "AO.raw"};
    Frame plain(scene, fs);
    plain.render();
    fs.ao.resolution = 1;
    Frame full(scene, fs);
    full.render();
    EXPECT_TRUE(same_bits(plain.ao.ao, full.ao.ao) && same_bits(plain.ao.ao_raw, full.ao.ao_raw));
    EXPECT_THROW(plain.graph.find("ao_low.planes"), Error) << "no low-resolution resource without the option";
    fs.ao.resolution = 2;
    Frame half(scene, fs);
    half.render();
    EXPECT_TRUE(half.is_live("ao_low.planes") && half.is_live("ao_low.gbuffer"));
    EXPECT_EQ(half.ao.ao.width, 96);
    EXPECT_EQ(half.ao.ao.height, 64);
    EXPECT_EQ(half.ao_low_out.ao.width, 48);
    EXPECT_FALSE(same_bits(plain.ao.ao, half.ao.ao)) << "half must change the estimate somewhere";
    fs.ao.resolution = 3;
    EXPECT_THROW(Frame(scene, fs), Error);
}

// (2) An open floor reads O = 0 exactly at every resolution for the methods with a tangent-plane
// test (gtao, hemisphere; test_ssao.cpp's OpenFloorIsUnoccluded bounds them by float rounding,
// which the plane tolerance absorbs): the downsampled depths lie on the floor's own plane, and
// the upsampling of zeros is zero. Seen from above and at a grazing angle with the sky above the
// horizon; sizes that 4 does not divide included.
TEST(AoResolution, OpenFloorReadsExactlyZero) {
    const View views[] = {look_at({0, 5, 0}, {0, 0, 0}, 128, 128, 60, {0, 0, -1}),
                          look_at({0, 1, 0}, {0, 0, -7}, 162, 118, 60, {0, 1, 0})};
    for (const View& v : views) {
        Synthetic s = render(v, {floor_plane()});
        for (AoMethod m : {AoMethod::Gtao, AoMethod::Hemisphere})
            for (int k : {1, 2, 4}) {
                LowRun r;
                run(s, m, 16, 0.5f, k, r);
                size_t nonzero = 0, covered = 0;
                for (size_t i = 0; i < s.gb.depth.data.size(); ++i) {
                    covered += s.gb.covered(i) ? 1 : 0;
                    nonzero += r.out.ao.data[i] != 0.f || r.out.ao_raw.data[i] != 0.f ? 1 : 0;
                }
                EXPECT_GT(covered, 1000u);
                EXPECT_EQ(nonzero, 0u) << ao_method_name(m) << " k=" << k << " view " << v.width;
            }
    }
}

// (3) Floor point at distance h from a wall, d = 1: O = (acos c - c sqrt(1 - c^2)) / pi, c = h / d
// (test_ssao.cpp's WallDistanceLimitClosedForm, same scene and pixel selection). gtao 16 samples,
// half resolution.
//  * The low-resolution estimate at the low pixels' own floor points is held to test_ssao's
//    tolerance for gtao at 16 samples, 0.045 (mean |error|): it is the same estimator on a
//    128 x 128 image of the same scene.
//  * The upsampled value at a full pixel is a weighted mean of its taps' values, so beyond the
//    estimator's own error it can be off by at most how much the exact O changes between the full
//    pixel's floor point and the farthest of its floor taps: the interpolation allowance, computed
//    here per pixel from the geometry (max over taps |O(h_tap) - O(h)|) and averaged. The upsampled
//    mean |error| must stay within 0.045 + that allowance.
TEST(AoResolution, WallClosedFormAtHalfResolution) {
    const float d = 1.0f;
    const double wall_x = 1.5;
    Synthetic s = render(look_at({-2.5, 4, 0}, {1.0, 0, 0}, 256, 256, 60, {0, 1, 0}),
                         {floor_plane(), plane_prim(dvec3(wall_x, 0, 0), dvec3(1, 0, 0))});
    auto closed_form = [&](double hd) { return wall_occlusion(hd, d); };
    LowRun r;
    run(s, AoMethod::Gtao, 16, d, 2, r);
    const View& lv = r.low.view;
    const GBuffer& lg = r.low_gb;
    auto low_world = [&](int X, int Y) {
        vec3 q = lv.unproject(float(X) + 0.5f, float(Y) + 0.5f, lg.depth.at(X, Y));
        return lv.eye + dvec3(lv.right * q.x + lv.up * q.y + lv.forward * q.z);
    };
    auto on_floor = [](float ny) { return std::abs(ny - 1.f) <= 1e-6f; };
    // The low estimate at its own points.
    double low_err = 0;
    size_t low_n = 0;
    for (int Y = 0; Y < lg.height; ++Y)
        for (int X = 0; X < lg.width; ++X) {
            if (!on_floor(lg.normal[1].at(X, Y)) || !(lg.depth.at(X, Y) < lg.background_depth)) continue;
            dvec3 q = low_world(X, Y);
            double hd = wall_x - q.x;
            if (hd < 0.05 * d || hd > 0.95 * d || std::abs(q.z) > 2.0) continue;
            low_err += std::abs(double(r.low_out.ao_raw.at(X, Y)) - closed_form(hd));
            ++low_n;
        }
    ASSERT_GT(low_n, 250u);
    low_err /= double(low_n);
    // The upsampled planes at the full pixels.
    double raw_err = 0, blur_err = 0, allowance = 0;
    size_t n = 0;
    const float sx = float(lg.width) / float(s.gb.width), sy = float(lg.height) / float(s.gb.height);
    for (int y = 0; y < s.gb.height; ++y)
        for (int x = 0; x < s.gb.width; ++x) {
            if (!on_floor(s.gb.normal[1].at(x, y))) continue;
            double px = s.gb.position[0].at(x, y), pz = s.gb.position[2].at(x, y);
            double hd = wall_x - px;
            if (hd < 0.05 * d || hd > 0.95 * d || std::abs(pz) > 2.0) continue;
            const double exact = closed_form(hd);
            // The same four taps as the upsampler: the low pixels around the full pixel's centre.
            const float u = (float(x) + 0.5f) * sx - 0.5f, v = (float(y) + 0.5f) * sy - 0.5f;
            double worst = 0;
            for (int j = 0; j < 4; ++j) {
                const int X = std::clamp(int(std::floor(u)) + (j & 1), 0, lg.width - 1);
                const int Y = std::clamp(int(std::floor(v)) + (j >> 1), 0, lg.height - 1);
                if (!on_floor(lg.normal[1].at(X, Y))) continue;  // wall taps get weight 0 (normals)
                worst = std::max(worst, std::abs(closed_form(wall_x - low_world(X, Y).x) - exact));
            }
            allowance += worst;
            raw_err += std::abs(double(r.out.ao_raw.at(x, y)) - exact);
            blur_err += std::abs(double(r.out.ao.at(x, y)) - exact);
            ++n;
        }
    ASSERT_GT(n, 1000u);
    raw_err /= double(n); blur_err /= double(n); allowance /= double(n);
    std::printf("wall d=1 gtao 16 half: low-res mae %.4f (%zu px); upsampled raw mae %.4f, blurred mae %.4f, allowance %.4f (%zu px)\n",
                low_err, low_n, raw_err, blur_err, allowance, n);
    const double tol = 0.045;
    EXPECT_LT(low_err, tol);
    EXPECT_LT(raw_err, tol + allowance);
    EXPECT_LT(blur_err, tol + allowance);
}

// (4) The upsampler alone, on hand-made planes: a fronto-parallel depth step at a column that is
// not a block boundary, two constants on its sides. Every full pixel keeps its own side's value
// bit for bit (the step, 1 unit, is far beyond tau = 0.1 d + 2 low footprints, about 0.08 here),
// and a constant plane comes out as that constant.
TEST(AoResolution, UpsamplerKeepsStepsAndConstants) {
    const View v = look_at({0, 0, 0}, {0, 0, -1}, 64, 48);
    for (int k : {2, 4}) {
        GBuffer full;
        full.width = 64; full.height = 48;
        full.background_depth = 1e30f;
        full.depth = Plane<float>(64, 48);
        for (int c = 0; c < 3; ++c) full.normal[c] = Plane<float>(64, 48);
        const int step = 29;  // columns < 29 at depth 2, the others at depth 3
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x) {
                full.depth.at(x, y) = x < step ? 2.f : 3.f;
                full.normal[2].at(x, y) = 1.f;  // facing the camera (which looks along -z)
            }
        GBuffer low;
        AoLowResolution lr;
        lr.gb = &low;
        downsample_for_ao(v, full, AoInputs{}, false, k, lr);
        ASSERT_EQ(low.width, 64 / k);
        // Hand-made low values: 0.25 where the low pixel took the near side, 0.75 the far side.
        Plane<float> sides(low.width, low.height), constant(low.width, low.height, 0.3f);
        for (size_t i = 0; i < sides.data.size(); ++i) sides.data[i] = low.depth.data[i] < 2.5f ? 0.25f : 0.75f;
        Plane<float> up_sides, up_constant;
        const Plane<float>* src[2] = {&sides, &constant};
        Plane<float>* dst[2] = {&up_sides, &up_constant};
        upsample_ao_planes(v, full, lr.view, low, 0.5f, src, dst, 2);
        size_t bled = 0, off_constant = 0;
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 64; ++x) {
                bled += up_sides.at(x, y) != (x < step ? 0.25f : 0.75f) ? 1 : 0;
                off_constant += up_constant.at(x, y) != 0.3f ? 1 : 0;
            }
        EXPECT_EQ(bled, 0u) << "k=" << k;
        EXPECT_EQ(off_constant, 0u) << "k=" << k;
        // The nearest rule: the block straddling the step took the near side.
        EXPECT_LT(low.depth.at(step / k, 0), 2.5f) << "k=" << k;
    }
}

// A background full pixel gets 0; a covered one never takes a background tap's value.
TEST(AoResolution, UpsamplerKeepsTheBackgroundOut) {
    Synthetic s = render(look_at({0, 1, 0}, {0, 0, -7}, 96, 72, 60, {0, 1, 0}), {floor_plane()});
    LowRun r;
    run(s, AoMethod::Gtao, 16, 0.5f, 4, r);
    Plane<float> ones(r.low_gb.width, r.low_gb.height, 1.f), up;
    const Plane<float>* src[1] = {&ones};
    Plane<float>* dst[1] = {&up};
    upsample_ao_planes(s.view, s.gb, r.low.view, r.low_gb, 0.5f, src, dst, 1);
    size_t bad = 0, bg = 0;
    for (size_t i = 0; i < up.data.size(); ++i) {
        bg += s.gb.covered(i) ? 0 : 1;
        bad += up.data[i] != (s.gb.covered(i) ? 1.f : 0.f) ? 1 : 0;
    }
    EXPECT_GT(bg, 100u);
    EXPECT_EQ(bad, 0u);
}

// (5) Bit-identical for any thread count, every method (ssdo with its colour planes), both sizes.
TEST(AoResolution, DeterministicAcrossThreadCounts) {
    Synthetic s = render(look_at({-2.5, 4, 0}, {1.0, 0, 0}, 150, 97), {floor_plane(), plane_prim(dvec3(1.5, 0, 0), dvec3(1, 0, 0))});
    for (int c = 0; c < 3; ++c) s.gb.albedo[c] = Plane<float>(150, 97, 0.5f);
    Plane<float> direct[3];
    for (int c = 0; c < 3; ++c) direct[c] = Plane<float>(150, 97, 0.2f * float(c + 1));
    for (AoMethod m : kMethods)
        for (int k : {2, 4}) {
            AoSettings st;
            st.method = m; st.samples = 16; st.radius = 1.0f; st.resolution = k;
            AoInputs in;
            in.ambient = vec3(1.0f, 0.5f, 0.25f);
            for (int c = 0; c < 3; ++c) in.direct_radiance[c] = &direct[c];
            AoOutput out[2];
            for (int t = 0; t < 2; ++t) {
                GBuffer lg;
                AoOutput lo;
                AoLowResolution low;
                low.gb = &lg; low.out = &lo;
                AoStats stats;
                tbb::task_arena arena(t == 0 ? 1 : 3);
                arena.execute([&] { frame_detail::low_resolution_ao(st, s.view, s.gb, in, low, out[t], stats); });
            }
            EXPECT_TRUE(same_bits(out[0].ao, out[1].ao) && same_bits(out[0].ao_raw, out[1].ao_raw)) << ao_method_name(m) << " k=" << k;
            for (int c = 0; c < 3; ++c)
                EXPECT_TRUE(same_bits(out[0].ssdo_direct[c], out[1].ssdo_direct[c]) &&
                            same_bits(out[0].ssdo_indirect[c], out[1].ssdo_indirect[c]))
                    << ao_method_name(m) << " k=" << k;
            if (m == AoMethod::Ssdo) EXPECT_EQ(out[0].ssdo_direct[0].width, 150);
            size_t out_of_range = 0;
            for (float o : out[0].ao.data) out_of_range += o >= 0.f && o <= 1.f ? 0 : 1;
            EXPECT_EQ(out_of_range, 0u);
        }
}
}  // namespace
}  // namespace obscura
