// gbuffer/: the channel table (what buffers.exr, the PNGs and --buffers are generated from),
// allocation and its background values, and resolve_gbuffer over a hand-made visibility buffer,
// whose expected attributes are the barycentric interpolation of the triangle's vertices, computed
// here in double.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gbuffer/gbuffer.h"
#include "rasterizer/rasterizer.h"
#include "scene/scene.h"

using namespace obscura;

namespace {
constexpr int kCount = int(Channel::Count);

bool is_uint_channel(Channel c) { return c == Channel::Id || c == Channel::Overdraw; }

// ---- The channel table

TEST(GBufferChannels, TableFollowsTheEnumOrder) {
    const std::vector<ChannelInfo>& table = gbuffer_channels();
    ASSERT_EQ(table.size(), size_t(kCount));
    for (int c = 0; c < kCount; ++c) {
        EXPECT_EQ(table[size_t(c)].channel, Channel(c)) << c;
        EXPECT_EQ(&channel_info(Channel(c)), &table[size_t(c)]);
    }
}

TEST(GBufferChannels, ComponentsAndTypesAreThoseOfTheGBufferPlanes) {
    // gbuffer.h: Z 1, P 3, N 3, albedo 3, specular 3, shininess 1, id 1, overdraw 1, Ng 3, uv 2,
    // emission 3, occlusion 1.
    const int expected[kCount] = {1, 3, 3, 3, 3, 1, 1, 1, 3, 2, 3, 1};
    for (int c = 0; c < kCount; ++c) {
        const Channel ch = Channel(c);
        EXPECT_EQ(components(ch), expected[c]) << channel_info(ch).name;
        EXPECT_EQ(std::string(channel_info(ch).type), is_uint_channel(ch) ? "uint32" : "float") << channel_info(ch).name;
    }
}

TEST(GBufferChannels, NamesAreUniqueAndExrNamesArePrefixedByTheChannel) {
    std::set<std::string> names, exr_names;
    for (const ChannelInfo& info : gbuffer_channels()) {
        EXPECT_TRUE(names.insert(info.name).second) << info.name;
        for (const char* e : info.exr_names) {
            EXPECT_TRUE(exr_names.insert(e).second) << e;
            if (info.exr_names.size() > 1) EXPECT_EQ(std::string(e).rfind(std::string(info.name) + ".", 0), 0u) << e;
            else EXPECT_EQ(std::string(e), info.name);
        }
        EXPECT_GT(std::string(info.description).size(), 0u);
        EXPECT_GT(std::string(info.png_mapping).size(), 0u);
    }
}

TEST(GBufferChannels, ChannelSetHasOneBitPerChannel) {
    ChannelSet s;
    for (int c = 0; c < kCount; ++c) EXPECT_FALSE(s.has(Channel(c)));
    s.add(Channel::Normal);
    s.add(Channel::Uv);
    EXPECT_EQ(s.bits, (1u << int(Channel::Normal)) | (1u << int(Channel::Uv)));
    EXPECT_TRUE(s.has(Channel::Normal));
    EXPECT_FALSE(s.has(Channel::Albedo));
    const ChannelSet all = ChannelSet::all();
    for (int c = 0; c < kCount; ++c) EXPECT_TRUE(all.has(Channel(c)));
    EXPECT_EQ(all.bits >> kCount, 0u);
}

// ---- Allocation

TEST(GBufferAllocate, DepthIsAlwaysAllocatedAndBytesAreThePlanesBytes) {
    GBuffer gb;
    ChannelSet s;
    s.add(Channel::Normal);
    gb.allocate(10, 7, s);
    EXPECT_TRUE(gb.allocated.has(Channel::Depth));
    EXPECT_TRUE(gb.allocated.has(Channel::Normal));
    EXPECT_FALSE(gb.allocated.has(Channel::Albedo));
    EXPECT_TRUE(gb.albedo[0].empty());
    EXPECT_TRUE(gb.id.empty());
    EXPECT_EQ(gb.bytes(), size_t(10 * 7) * (1 + 3) * sizeof(float));
    gb.allocate(10, 7, ChannelSet::all());
    size_t per_pixel = 0;
    for (int c = 0; c < kCount; ++c) per_pixel += size_t(components(Channel(c))) * 4;  // every component is 4 bytes
    EXPECT_EQ(gb.bytes(), size_t(10 * 7) * per_pixel);
}

TEST(GBufferAllocate, PlanesAccessorsCoverExactlyTheirType) {
    GBuffer gb;
    gb.allocate(4, 4, ChannelSet::all());
    for (int c = 0; c < kCount; ++c) {
        const Channel ch = Channel(c);
        if (is_uint_channel(ch)) {
            EXPECT_EQ(gb.float_plane(ch, 0), nullptr);
            ASSERT_NE(gb.uint_plane(ch), nullptr);
        } else {
            EXPECT_EQ(gb.uint_plane(ch), nullptr);
            std::set<const void*> distinct;
            for (int k = 0; k < components(ch); ++k) {
                const Plane<float>* p = gb.float_plane(ch, k);
                ASSERT_NE(p, nullptr);
                EXPECT_EQ(p->width, 4);
                distinct.insert(p);
            }
            EXPECT_EQ(distinct.size(), size_t(components(ch))) << channel_info(ch).name;
        }
    }
}

// The background value the table documents, as a number (Z's is the view's far value, described).
double documented_background(Channel c) { return std::strtod(channel_info(c).background, nullptr); }

TEST(GBufferAllocate, AFirstAllocationHoldsTheDocumentedBackground) {
    GBuffer gb;
    gb.background_depth = 250.0f;
    gb.allocate(3, 2, ChannelSet::all());
    for (float z : gb.depth.data) EXPECT_EQ(z, 250.0f);
    for (int c = 0; c < kCount; ++c) {
        const Channel ch = Channel(c);
        if (ch == Channel::Depth || ch == Channel::Overdraw) continue;  // overdraw: the rasterizer's counts
        for (int k = 0; k < components(ch); ++k) {
            if (is_uint_channel(ch))
                for (uint32_t v : gb.uint_plane(ch)->data) EXPECT_EQ(double(v), documented_background(ch)) << channel_info(ch).name;
            else
                for (float v : gb.float_plane(ch, k)->data) EXPECT_EQ(double(v), documented_background(ch)) << channel_info(ch).name;
        }
    }
    EXPECT_EQ(documented_background(Channel::Id), double(kNoGeometry));
}

// ---- Resolve

// One triangle in the plane z = 0 seen from z = 4 along -z, with distinct vertex normals and uvs,
// material 1 of the scene and object 3.
struct Fixture {
    Scene scene;
    View view;
    VisibilityBuffer vis;
    dvec3 p[3] = {{-1, -1, 0}, {3, -1, 0}, {-1, 3, 0}};
    vec3 n[3] = {{0, 0, 1}, {0.6f, 0, 0.8f}, {0, 0.6f, 0.8f}};
    vec2 uv[3] = {{0, 0}, {1, 0}, {0, 1}};
    static constexpr int kW = 13, kH = 3;  // not a multiple of 8: the 8-wide loop and its scalar tail
    static constexpr float kBackground = 100.0f;

    Fixture() {
        scene.materials.resize(2);
        Material& m = scene.materials[1];
        m.diffuse = {0.25f, 0.5f, 0.75f};
        m.specular = {0.125f, 0.25f, 0.5f};
        m.shininess = 32.0f;
        m.emissive = {0.5f, 0.25f, 0.0f};
        append_mesh(scene, {p[0], p[1], p[2]}, {n[0], n[1], n[2]}, {uv[0], uv[1], uv[2]}, {0, 1, 2}, 1, 3);
        view.width = kW;
        view.height = kH;
        view.eye = {0, 0, 4};
        view.zfar = kBackground;
        vis.allocate(kW, kH, true);
        for (int y = 0; y < kH; ++y)
            for (int x = 0; x < kW; ++x) {
                const size_t i = size_t(y) * kW + size_t(x);
                vis.fragments.data[i] = uint32_t(x + y);
                vis.back_facing.data[i] = 0;
                if (!covered(x, y)) {
                    vis.triangle.data[i] = kNoTriangle;
                    vis.inv_w.data[i] = 0.0f;
                    vis.b1.data[i] = vis.b2.data[i] = 0.5f;  // left as garbage: meaningless where uncovered
                    continue;
                }
                vis.triangle.data[i] = 0;
                vis.inv_w.data[i] = 0.25f;  // depth 4: the plane z = 0 from the eye
                vis.b1.data[i] = float(x) / 32.0f;
                vis.b2.data[i] = float(y + 1) / 8.0f;
                vis.back_facing.data[i] = x == 7 && y == 1 ? 1 : 0;
            }
    }
    // Row 0: an empty block of 8, then a mixed tail; row 1: a full block of 8; row 2: mixed.
    static bool covered(int x, int y) {
        if (y == 0) return x >= 8 && x % 2 == 1;
        if (y == 1) return x != 12;
        return (x + 2 * y) % 5 != 0;
    }
};

// Every component of every plane set to a value no resolve writes.
void poison(GBuffer& gb) {
    for (int c = 0; c < kCount; ++c) {
        const Channel ch = Channel(c);
        if (is_uint_channel(ch)) {
            auto* p = const_cast<Plane<uint32_t>*>(gb.uint_plane(ch));
            std::fill(p->data.begin(), p->data.end(), 0xdeadbeefu);
        } else {
            for (int k = 0; k < components(ch); ++k) {
                auto* p = const_cast<Plane<float>*>(gb.float_plane(ch, k));
                std::fill(p->data.begin(), p->data.end(), -12345.0f);
            }
        }
    }
}

TEST(GBufferResolve, EveryPixelOfEveryChannelIsWrittenWithTheInterpolatedAttributes) {
    Fixture f;
    GBuffer gb;
    gb.background_depth = Fixture::kBackground;
    gb.allocate(Fixture::kW, Fixture::kH, ChannelSet::all());
    poison(gb);
    resolve_gbuffer(f.scene, f.view, f.vis, ChannelSet::all(), gb);
    for (int y = 0; y < Fixture::kH; ++y)
        for (int x = 0; x < Fixture::kW; ++x) {
            const size_t i = size_t(y) * Fixture::kW + size_t(x);
            SCOPED_TRACE(::testing::Message() << "pixel " << x << "," << y);
            EXPECT_EQ(gb.overdraw.data[i], uint32_t(x + y));  // the rasterizer's counts, copied
            if (!Fixture::covered(x, y)) {
                EXPECT_EQ(gb.depth.data[i], Fixture::kBackground);
                for (int k = 0; k < 3; ++k) {
                    EXPECT_EQ(gb.position[k].data[i], 0.0f);
                    EXPECT_EQ(gb.normal[k].data[i], 0.0f);
                    EXPECT_EQ(gb.albedo[k].data[i], 0.0f);
                    EXPECT_EQ(gb.specular[k].data[i], 0.0f);
                    EXPECT_EQ(gb.geometric_normal[k].data[i], 0.0f);
                    EXPECT_EQ(gb.emission[k].data[i], 0.0f);
                }
                EXPECT_EQ(gb.shininess.data[i], 0.0f);
                EXPECT_EQ(gb.uv[0].data[i], 0.0f);
                EXPECT_EQ(gb.uv[1].data[i], 0.0f);
                EXPECT_EQ(gb.id.data[i], kNoGeometry);
                EXPECT_EQ(gb.occlusion.data[i], 1.0f);
                EXPECT_FALSE(gb.covered(i));
                continue;
            }
            EXPECT_TRUE(gb.covered(i));
            const double b1 = double(f.vis.b1.data[i]), b2 = double(f.vis.b2.data[i]), b0 = 1.0 - b1 - b2;
            EXPECT_EQ(gb.depth.data[i], 4.0f);  // 1 / (1/w), exact for 1/w = 1/4
            const dvec3 pos = b0 * f.p[0] + b1 * f.p[1] + b2 * f.p[2];
            dvec3 nrm = b0 * dvec3(f.n[0]) + b1 * dvec3(f.n[1]) + b2 * dvec3(f.n[2]);
            nrm /= std::sqrt(glm::dot(nrm, nrm));
            if (f.vis.back_facing.data[i]) nrm = -nrm;  // the back face of a double-sided triangle
            for (int k = 0; k < 3; ++k) {
                EXPECT_NEAR(gb.position[k].data[i], pos[k], 1e-5) << k;
                EXPECT_NEAR(gb.normal[k].data[i], nrm[k], 1e-6) << k;
                EXPECT_EQ(gb.geometric_normal[k].data[i], gb.normal[k].data[i]) << k;  // no normal map
                EXPECT_EQ(gb.albedo[k].data[i], f.scene.materials[1].diffuse[k]);
                EXPECT_EQ(gb.specular[k].data[i], f.scene.materials[1].specular[k]);
                EXPECT_EQ(gb.emission[k].data[i], f.scene.materials[1].emissive[k]);
            }
            EXPECT_EQ(gb.shininess.data[i], 32.0f);
            // uv = b0 (0,0) + b1 (1,0) + b2 (0,1) = (b1, b2).
            EXPECT_NEAR(gb.uv[0].data[i], b1, 1e-7);
            EXPECT_NEAR(gb.uv[1].data[i], b2, 1e-7);
            EXPECT_EQ(gb.id.data[i], 1u | (3u << 16));  // material in bits 0-15, object in 16-31
            EXPECT_EQ(gb.occlusion.data[i], 1.0f);  // no occlusion texture: open
        }
}

TEST(GBufferResolve, DepthIsClampedToHalfTheBackground) {
    Fixture f;
    for (float& w : f.vis.inv_w.data)
        if (w > 0.0f) w = 1.0f / 512.0f;  // depth 512, beyond the background of 100
    GBuffer gb;
    gb.background_depth = Fixture::kBackground;
    ChannelSet z;
    z.add(Channel::Depth);
    gb.allocate(Fixture::kW, Fixture::kH, z);
    resolve_gbuffer(f.scene, f.view, f.vis, z, gb);
    for (size_t i = 0; i < gb.depth.data.size(); ++i) {
        const bool cov = f.vis.triangle.data[i] != kNoTriangle;
        EXPECT_EQ(gb.depth.data[i], cov ? Fixture::kBackground * 0.5f : Fixture::kBackground) << i;
        EXPECT_EQ(gb.covered(i), cov) << i;  // a covered pixel stays distinguishable from the background
    }
}

TEST(GBufferResolve, EachChannelAloneGivesTheSameBitsAndTouchesNothingElse) {
    Fixture f;
    GBuffer all;
    all.background_depth = Fixture::kBackground;
    all.allocate(Fixture::kW, Fixture::kH, ChannelSet::all());
    resolve_gbuffer(f.scene, f.view, f.vis, ChannelSet::all(), all);
    for (int c = 0; c < kCount; ++c) {
        const Channel ch = Channel(c);
        SCOPED_TRACE(channel_info(ch).name);
        GBuffer one;
        one.background_depth = Fixture::kBackground;
        one.allocate(Fixture::kW, Fixture::kH, ChannelSet::all());
        poison(one);
        ChannelSet s;
        s.add(ch);
        resolve_gbuffer(f.scene, f.view, f.vis, s, one);
        for (int d = 0; d < kCount; ++d) {
            const Channel other = Channel(d);
            for (int k = 0; k < components(other); ++k) {
                if (is_uint_channel(other)) {
                    const auto& got = one.uint_plane(other)->data;
                    for (size_t i = 0; i < got.size(); ++i)
                        ASSERT_EQ(got[i], other == ch ? all.uint_plane(other)->data[i] : 0xdeadbeefu) << channel_info(other).name << " " << i;
                } else {
                    const auto& got = one.float_plane(other, k)->data;
                    for (size_t i = 0; i < got.size(); ++i) {
                        const float want = other == ch ? all.float_plane(other, k)->data[i] : -12345.0f;
                        ASSERT_EQ(std::memcmp(&got[i], &want, sizeof want), 0) << channel_info(other).name << "[" << k << "] " << i;
                    }
                }
            }
        }
    }
}
}  // namespace
