// Golden hashes: every frame of tests/golden/golden_frames.cpp is rendered and the XXH3-64 hash
// of each live plane's raw bytes compared with the value committed in tests/golden/frames.txt.
// The build is x86-64-v3 with explicit contraction and no fast-math, so the same source must give
// the same bits on every machine of that baseline and at every thread count: a mismatch names the
// frame and every plane that moved. When a change is meant to move bits, `make golden` rewrites
// the file and the commit says why. (ARCHITECTURE.md lists the CPUs the values held on.)
#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/error.h"
#include "golden/golden_frames.h"
#include "test_support.h"

using namespace obscura;
using namespace obscura::golden;

namespace {
const std::vector<GoldenRecord>& committed() {
    static const std::vector<GoldenRecord> records = read_golden(OBSCURA_GOLDEN_FILE);
    return records;
}
const GoldenRecord* committed_record(const std::string& name) {
    for (const GoldenRecord& r : committed())
        if (r.name == name) return &r;
    return nullptr;
}

class Golden : public ::testing::TestWithParam<size_t> {};
}  // namespace

TEST_P(Golden, EveryPlaneHasItsCommittedHash) {
    const GoldenFrame& f = golden_frames()[GetParam()];
    if (f.shared()) OBSCURA_REQUIRE_SHARED();
    const GoldenRecord* expected = committed_record(f.name);
    ASSERT_NE(expected, nullptr) << "frame " << f.name << " has no hashes in " OBSCURA_GOLDEN_FILE << " (run `make golden`)";
    const Scene scene = load_golden_scene(f, obscura::testing::shared_dir());
    Frame frame(scene, f.settings);
    frame.render();
    const GoldenRecord actual = hash_frame(f, frame);
    ASSERT_GE(actual.planes.size(), 2u) << f.name;
    for (const std::string& problem : compare_records(*expected, actual)) ADD_FAILURE() << problem;
}

INSTANTIATE_TEST_SUITE_P(Frames, Golden, ::testing::Range(size_t(0), golden_frames().size()),
                         [](const ::testing::TestParamInfo<size_t>& info) {
                             std::string name = golden_frames()[info.param].name;
                             for (char& c : name)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return name;
                         });

// The table covers what the golden file promises to pin, and the file matches the table.
TEST(GoldenFile, HoldsExactlyTheFramesOfTheTable) {
    ASSERT_GE(golden_frames().size(), 20u);
    for (const GoldenFrame& f : golden_frames()) EXPECT_NE(committed_record(f.name), nullptr) << f.name << " (run `make golden`)";
    for (const GoldenRecord& r : committed()) {
        bool defined = false;
        for (const GoldenFrame& f : golden_frames()) defined = defined || f.name == r.name;
        EXPECT_TRUE(defined) << "frames.txt holds " << r.name << ", which golden_frames() no longer defines";
    }
    bool pipelines[3] = {}, methods[7] = {}, tiled = false, clustered = false, ssaa = false, blend = false, far = false,
         shared = false;
    for (const GoldenFrame& f : golden_frames()) {
        pipelines[int(f.settings.pipeline)] = true;
        methods[int(f.settings.ao.method)] = true;
        tiled |= f.settings.light_culling == LightCulling::Tiled;
        clustered |= f.settings.light_culling == LightCulling::Clustered;
        ssaa |= f.settings.ssaa > 1;
        blend |= !f.blend.empty();
        far |= f.offset != dvec3(0.0);
        shared |= f.shared();
        EXPECT_FALSE(f.settings.width % 64 == 0 && f.settings.height % 64 == 0) << f.name << ": whole tiles only";
    }
    for (bool p : pipelines) EXPECT_TRUE(p);
    for (AoMethod m : {AoMethod::None, AoMethod::Crytek, AoMethod::Hemisphere, AoMethod::Hbao, AoMethod::Gtao,
                       AoMethod::Ssdo, AoMethod::Raytraced})
        EXPECT_TRUE(methods[int(m)]) << ao_method_name(m);
    EXPECT_TRUE(tiled && clustered && ssaa && blend && far && shared);
}

// XXH3-64 is the upstream algorithm (a plane hash means the same on every machine and in every
// xxHash build): inputs of 1 to 3 bytes computed from the specification (xxHash's
// doc/xxhash_spec.md, "XXH3 ... len 1-3": the bytes and length combined into 32 bits, xored with
// the first two 32-bit words of the default secret, then the XXH64 avalanche), and the empty
// input's published value (xxhsum's sanity vectors, seed 0).
namespace {
uint64_t xxh64_avalanche(uint64_t h) {
    h ^= h >> 33;
    h *= 0xC2B2AE3D27D4EB4Full;
    h ^= h >> 29;
    h *= 0x165667B19E3779F9ull;
    h ^= h >> 32;
    return h;
}
uint64_t xxh3_1to3_from_spec(const uint8_t* in, size_t len) {
    const uint32_t c1 = in[0], c2 = in[len >> 1], c3 = in[len - 1];
    const uint32_t combined = (c1 << 16) | (c2 << 24) | c3 | (uint32_t(len) << 8);
    const uint64_t bitflip = uint64_t(0x396cfeb8u ^ 0xbe4ba423u);  // secret bytes b8 fe 6c 39 | 23 a4 4b be, little-endian
    return xxh64_avalanche(uint64_t(combined) ^ bitflip);
}
}  // namespace

TEST(GoldenFile, Xxh3MatchesItsSpecification) {
    EXPECT_EQ(xxh3_64("", 0), 0x2D06800538D394C2ull);
    const uint8_t bytes[3] = {0x00, 0x61, 0xff};
    for (size_t len = 1; len <= 3; ++len) EXPECT_EQ(xxh3_64(bytes, len), xxh3_1to3_from_spec(bytes, len)) << len << " bytes";
}

// A plane whose bytes change is named, with the frame; so are a plane that appears, one that
// goes away and a changed definition.
TEST(GoldenFile, ComparisonNamesTheFrameAndThePlaneThatMoved) {
    const GoldenFrame& f = golden_frames().front();
    const Scene scene = load_golden_scene(f, "");
    Frame frame(scene, f.settings);
    frame.render();
    const GoldenRecord clean = hash_frame(f, frame);
    EXPECT_TRUE(compare_records(clean, clean).empty());
    // One bit of one beauty pixel.
    uint32_t bits;
    std::memcpy(&bits, &frame.beauty[1].data[7], 4);
    bits ^= 1u;
    std::memcpy(&frame.beauty[1].data[7], &bits, 4);
    const GoldenRecord moved = hash_frame(f, frame);
    const std::vector<std::string> problems = compare_records(clean, moved);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_NE(problems[0].find("frame " + f.name), std::string::npos) << problems[0];
    EXPECT_NE(problems[0].find("plane beauty.G moved"), std::string::npos) << problems[0];

    GoldenRecord fewer = clean, renamed = clean;
    fewer.planes.pop_back();
    renamed.description += " changed";
    EXPECT_NE(compare_records(fewer, clean).at(0).find("is live now and has no committed hash"), std::string::npos);
    EXPECT_NE(compare_records(clean, fewer).at(0).find("is no longer live"), std::string::npos);
    EXPECT_NE(compare_records(renamed, clean).at(0).find("definition changed"), std::string::npos);
}

// The file format round-trips, and a malformed line is refused naming the file and the line.
TEST(GoldenFile, ReadsWhatItWritesAndRefusesMalformedLines) {
    const std::string dir = ::testing::TempDir();
    GoldenRecord r{"a-frame", "scene=builtin:plane size=3x2", {{"Z", "3x2", 0x0123456789abcdefull}, {"beauty.R", "3x2", 42}}};
    {
        std::ofstream out(dir + "/golden_ok.txt");
        write_golden(out, {r}, "header\nsecond line");
    }
    const std::vector<GoldenRecord> back = read_golden(dir + "/golden_ok.txt");
    ASSERT_EQ(back.size(), 1u);
    EXPECT_EQ(back[0].name, r.name);
    EXPECT_EQ(back[0].description, r.description);
    ASSERT_EQ(back[0].planes.size(), 2u);
    EXPECT_EQ(back[0].planes[0].hash, 0x0123456789abcdefull);
    EXPECT_EQ(back[0].planes[1].hash, 42u);
    EXPECT_TRUE(compare_records(r, back[0]).empty());
    {
        std::ofstream out(dir + "/golden_bad.txt");
        out << "frame x\n  Z 3x2 12345\n";
    }
    try {
        read_golden(dir + "/golden_bad.txt");
        ADD_FAILURE() << "a short hash was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("golden_bad.txt: line 2"), std::string::npos) << e.what();
    }
}
