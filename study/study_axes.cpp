// The study's axes: the registration point of every setting the map sweeps beyond method and
// samples (study.h). An option adds its axis here: a name, whether it is cheap enough for the
// default study, and its variants (a label, the methods and sample counts it applies to, and what
// it changes in the row's FrameSettings).
#include <algorithm>

#include "core/error.h"
#include "frame/frame.h"
#include "study/study.h"

namespace obscura {
namespace {
const std::vector<AoMethod> kScreenSpace = [] {
    std::vector<AoMethod> v;
    for (AoMethod m : kAoMethods)
        if (is_screen_space(m)) v.push_back(m);
    return v;
}();

std::vector<StudyAxis> make_axes() {
    std::vector<StudyAxis> axes;
    // The horizon methods' step distribution (AoSettings::step_power, default 1): larger powers
    // spend steps near the pixel. Cheap: the same taps, only where they land.
    axes.push_back({"step_power", "hbao and gtao steps at ((j + jitter) / S)^p of the screen radius, p = 2, 3", true,
                    {{"step_power=2", "step_power", {AoMethod::Hbao, AoMethod::Gtao}, {}, [](FrameSettings& f) { f.ao.step_power = 2.0f; }},
                     {"step_power=3", "step_power", {AoMethod::Hbao, AoMethod::Gtao}, {}, [](FrameSettings& f) { f.ao.step_power = 3.0f; }}}});
    // The depth-aware blur (AoSettings::blur_radius, default 2): none shows each estimator's raw
    // noise; 4 trades detail for less noise. Every screen-space method, at the sample counts where
    // noise matters most (the blur's cost does not depend on samples).
    axes.push_back({"blur", "depth-aware blur radius 0 (none) and 4 pixels (default 2)", true,
                    {{"blur=0", "blur", kScreenSpace, {4, 16}, [](FrameSettings& f) { f.ao.blur_radius = 0; }},
                     {"blur=4", "blur", kScreenSpace, {4, 16}, [](FrameSettings& f) { f.ao.blur_radius = 4; }}}});
    // The self-occlusion guards of crytek, hemisphere, ssdo and hbao (default 0.02): none and
    // twice the default. Not in the default set: it mostly moves bias on flat surfaces.
    axes.push_back({"bias", "self-occlusion guards 0 and 0.04 (default 0.02)", false,
                    {{"guard=0", "bias", {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Ssdo}, {},
                      [](FrameSettings& f) {
                          f.ao.crytek_depth_bias = f.ao.hemisphere_height_bias = f.ao.ssdo_height_bias = f.ao.hbao_angle_bias = 0.0f;
                      }},
                     {"guard=0.04", "bias", {AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Ssdo}, {},
                      [](FrameSettings& f) {
                          f.ao.crytek_depth_bias = f.ao.hemisphere_height_bias = f.ao.ssdo_height_bias = f.ao.hbao_angle_bias = 0.04f;
                      }}}});
    // The guard band (AoSettings::guard_band): depth and normals rasterised beyond the screen so
    // taps near the edge find occluders just off it; auto sizes it from the projected radius.
    axes.push_back({"guard_band", "depth and normals rasterised beyond each edge: auto (the projected AO radius, capped)", true,
                    {{"band=auto", "guard_band", {AoMethod::Hemisphere, AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.guard_band = kAoGuardBandAuto; }}}});
    // Hybrid AO (--ao hybrid): gtao at the row's samples where the confidence test trusts the
    // depth buffer, ray-traced elsewhere with 16 or 64 rays.
    axes.push_back({"hybrid", "gtao where the depth buffer saw what matters, rays (16 or 64) elsewhere", true,
                    {{"hybrid rays=16", "hybrid", {AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.method = AoMethod::Hybrid; f.ao.hybrid_rays = 16; }},
                     {"hybrid rays=64", "hybrid", {AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.method = AoMethod::Hybrid; f.ao.hybrid_rays = 64; }}}});
    // The deep G-buffer's second layer (--ao-layers 2) and the occluder-thickness assumption
    // (--ao-thickness, here half the AO radius), for the methods that read them.
    axes.push_back({"layers", "the deep G-buffer's second depth layer (--ao-layers 2)", true,
                    {{"layers=2", "layers", {AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao, AoMethod::Ssdo}, {16},
                      [](FrameSettings& f) { f.ao.layers = 2; }},
                     {"layers=2 band=auto", "layers", {AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.layers = 2; f.ao.guard_band = kAoGuardBandAuto; }}}});
    axes.push_back({"thickness", "occluders taken to be half the AO radius thick (--ao-thickness), one and two layers", true,
                    {{"thickness=0.5r", "thickness", {AoMethod::Hemisphere, AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.thickness = 0.5f * f.ao.radius; }},
                     {"layers=2 thickness=0.5r", "thickness", {AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.layers = 2; f.ao.thickness = 0.5f * f.ao.radius; }}}});
    // Lower-resolution AO (--ao-resolution), upsampled with depth and normals.
    axes.push_back({"resolution", "screen-space AO at half and quarter resolution, upsampled (--ao-resolution)", true,
                    {{"resolution=half", "resolution", {AoMethod::Hemisphere, AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.resolution = 2; }},
                     {"resolution=quarter", "resolution", {AoMethod::Hemisphere, AoMethod::Gtao}, {16},
                      [](FrameSettings& f) { f.ao.resolution = 4; }}}});
    // Adaptive ray-traced AO (--ao-target-error E): one row per target standard error, from the
    // 32-ray minimum (the row of 32 samples) up to the default cap.
    auto adaptive = [](float e) {
        return StudyVariant{"target=" + std::string(e == 0.04f ? "0.04" : e == 0.02f ? "0.02" : "0.01"), "adaptive",
                            {AoMethod::Raytraced}, {32}, [e](FrameSettings& f) { f.ao.target_error = e; }};
    };
    axes.push_back({"adaptive", "ray-traced AO sampled per pixel until its standard error is <= E = 0.04, 0.02, 0.01", true,
                    {adaptive(0.04f), adaptive(0.02f), adaptive(0.01f)}});
    // The compact G-buffer (--gbuffer-format compact): AO from octahedral 16-bit normals against the
    // reference, beside the float rows. Not fast: the study's compact section (study_compact.cpp)
    // already measures it against full float by default.
    axes.push_back({"gbuffer_format", "the compact G-buffer (--gbuffer-format compact: octahedral 2x16-bit N)", false,
                    {{"gbuffer=compact", "gbuffer_format", kScreenSpace, {16},
                      [](FrameSettings& f) { f.gbuffer_format = GBufferFormat::Compact; }}}});
    return axes;
}
}  // namespace

const std::vector<StudyAxis>& study_axes() {
    static const std::vector<StudyAxis> axes = make_axes();
    return axes;
}

std::vector<std::string> default_study_axes() {
    std::vector<std::string> names;
    for (const StudyAxis& a : study_axes())
        if (a.fast) names.push_back(a.name);
    return names;
}

std::vector<StudyVariant> study_variants(const std::vector<std::string>& names) {
    std::vector<StudyVariant> out;
    for (size_t i = 0; i < names.size(); ++i) {
        if (std::find(names.begin(), names.begin() + long(i), names[i]) != names.begin() + long(i)) continue;  // repeats once
        auto it = std::find_if(study_axes().begin(), study_axes().end(), [&](const StudyAxis& a) { return a.name == names[i]; });
        if (it == study_axes().end()) {
            std::string known;
            for (const StudyAxis& a : study_axes()) known += (known.empty() ? "" : ", ") + a.name;
            throw UsageError("study: unknown axis '" + names[i] + "' (axes: " + known + ")");
        }
        out.insert(out.end(), it->variants.begin(), it->variants.end());
    }
    return out;
}
}  // namespace obscura
