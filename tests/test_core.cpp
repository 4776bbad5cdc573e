// core/: Plane's layout and storage reuse, the counter-based random numbers (random.h) and whole-or-nothing file output (file_io.h). Every expected value
// is computed here from the definition (PCG, Jarzynski & Olano 2020; row-major indexing), not copied from a run.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "core/encoding.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/plane.h"
#include "core/random.h"

namespace fs = std::filesystem;
using namespace obscura;

namespace {
// ---- Plane

TEST(Plane, IsRowMajorAndContiguous) {
    Plane<int> p(5, 3, -1);
    ASSERT_EQ(p.data.size(), 15u);
    EXPECT_EQ(p.bytes(), 15 * sizeof(int));
    for (int v : p.data) EXPECT_EQ(v, -1);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x) p.at(x, y) = 10 * y + x;
    for (size_t i = 0; i < p.data.size(); ++i) EXPECT_EQ(p.data[i], int(10 * (i / 5) + i % 5)) << i;
    for (int y = 0; y < 3; ++y) {
        EXPECT_EQ(p.row(y), p.data.data() + 5 * y);
        EXPECT_EQ(p.row(y)[4], 10 * y + 4);
    }
    const Plane<int>& c = p;
    EXPECT_EQ(c.at(2, 1), 12);
    EXPECT_EQ(c.row(2)[0], 20);
}

TEST(Plane, StorageIsCacheLineAligned) {
    for (int w : {1, 3, 17, 64}) {
        Plane<float> p(w, 3);
        EXPECT_EQ(reinterpret_cast<uintptr_t>(p.data.data()) % 64, 0u) << w;
    }
}

TEST(Plane, DefaultIsEmpty) {
    Plane<float> p;
    EXPECT_TRUE(p.empty());
    EXPECT_EQ(p.bytes(), 0u);
    EXPECT_FALSE(Plane<float>(1, 1).empty());
}

TEST(Plane, ResizeToTheSameSizeKeepsStorageAndContent) {
    Plane<float> p(8, 4, 2.5f);
    const float* storage = p.data.data();
    p.at(3, 2) = 7.0f;
    p.resize(8, 4);
    EXPECT_EQ(p.data.data(), storage);
    EXPECT_EQ(p.at(3, 2), 7.0f);  // the last writer's content, as plane.h says
    EXPECT_EQ(p.at(0, 0), 2.5f);
    p.resize(8, 4, -1.0f);
    EXPECT_EQ(p.data.data(), storage);
    for (float v : p.data) EXPECT_EQ(v, -1.0f);
}

// Switches the poisoning of fresh plane storage for one scope.
struct Poison {
    bool was = poison_fresh_planes();
    explicit Poison(bool on) { set_poison_fresh_planes(on); }
    ~Poison() { set_poison_fresh_planes(was); }
};

TEST(Plane, ResizeToAnotherSizeLeavesTheContentToTheWriter) {
    const Poison on(true);
    Plane<uint32_t> p(4, 4, 9u);
    EXPECT_TRUE(p.resize(3, 5));
    EXPECT_EQ(p.width, 3);
    EXPECT_EQ(p.height, 5);
    ASSERT_EQ(p.data.size(), 15u);
    for (uint32_t v : p.data) EXPECT_EQ(v, 0xa5a5a5a5u);  // nothing written but the poison
    EXPECT_FALSE(p.resize(3, 5));
    // Smaller, then larger than the first storage: each a size change, every pixel poisoned.
    Plane<float> f(64, 64, 1.0f);
    for (auto [w, h] : {std::pair{16, 8}, std::pair{100, 90}, std::pair{100, 90}}) {
        const bool changed = f.width != w || f.height != h;
        EXPECT_EQ(f.resize(w, h), changed) << w << "x" << h;
        ASSERT_EQ(f.data.size(), size_t(w) * size_t(h));
        if (changed) {
            for (float v : f.data) ASSERT_TRUE(std::isnan(v)) << w << "x" << h;
        }
        for (size_t i = 0; i < f.data.size(); ++i) f.data[i] = float(i);
    }
    for (size_t i = 0; i < f.data.size(); ++i) ASSERT_EQ(f.data[i], float(i));  // kept at the same size
    // A writer that misses pixels shows them: the poison reaches what reads the plane.
    Plane<float> half;
    half.resize(10, 2);
    for (int x = 0; x < 10; ++x) half.at(x, 0) = 0.0f;
    float sum = 0.0f;
    for (float v : half.data) sum += v;
    EXPECT_TRUE(std::isnan(sum));
}

TEST(Plane, FillsAreEveryPixelOnAnyThreadCount) {
    // Large enough for the parallel fill (several 256 KiB chunks, and a partial last one).
    for (int threads : {1, 3}) {
        tbb::task_arena arena(threads);
        arena.execute([&] {
            Plane<float> p(1000, 701, -0.0f);
            for (float v : p.data) ASSERT_EQ(std::signbit(v) ? 1 : 0, 1);
            p.resize(1000, 701, 2.5f);
            for (float v : p.data) ASSERT_EQ(v, 2.5f);
            Plane<uint8_t> b(999, 1001, uint8_t(7));
            for (uint8_t v : b.data) ASSERT_EQ(v, 7);
            b.fill(uint8_t(200));
            for (uint8_t v : b.data) ASSERT_EQ(v, 200);
            Plane<uint32_t> u(1021, 513, 0xdeadbeefu);
            for (uint32_t v : u.data) ASSERT_EQ(v, 0xdeadbeefu);
        });
    }
}

TEST(Plane, ResizeWithAValueFillsEveryPixel) {
    Plane<uint32_t> q(4, 4, 9u);
    q.resize(2, 2, 0xffffffffu);
    ASSERT_EQ(q.data.size(), 4u);
    for (uint32_t v : q.data) EXPECT_EQ(v, 0xffffffffu);
    // Same width and height but no storage (a moved-from or cleared plane) is not "the same size".
    q.data.clear();
    q.resize(2, 2, 5u);
    ASSERT_EQ(q.data.size(), 4u);
    for (uint32_t v : q.data) EXPECT_EQ(v, 5u);
}

// ---- random.h

// PCG's RXS-M-XS output permutation of an LCG step, written out in 64-bit arithmetic modulo 2^32
// (Jarzynski & Olano 2020, listing "pcg").
uint32_t pcg_reference(uint32_t v) {
    const uint64_t m = 0xffffffffull;
    const uint64_t state = (uint64_t(v) * 747796405ull + 2891336453ull) & m;
    const uint64_t shift = (state >> 28) + 4;
    const uint64_t word = (((state >> shift) ^ state) * 277803737ull) & m;
    return uint32_t((word >> 22) ^ word);
}

TEST(Random, PcgHashIsThePublishedPermutation) {
    for (uint32_t v : {0u, 1u, 2u, 42u, 0x9e3779b9u, 0x7fffffffu, 0x80000000u, 0xfffffffeu, 0xffffffffu})
        EXPECT_EQ(pcg_hash(v), pcg_reference(v)) << v;
    for (uint32_t v = 0; v < 100000; v += 7) ASSERT_EQ(pcg_hash(v), pcg_reference(v)) << v;
}

TEST(Random, PcgHashIsABijection) {
    // Each step is invertible on 32 bits (an LCG step with an odd multiplier, a xorshift by at
    // least 4, an odd multiply, a xorshift by 22), so distinct inputs never collide.
    std::vector<uint32_t> out;
    const uint32_t n = 1u << 20;
    out.reserve(n);
    for (uint32_t v = 0; v < n; ++v) out.push_back(pcg_hash(v * 2654435761u));  // spread over the range
    std::sort(out.begin(), out.end());
    EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end());
}

TEST(Random, HashCombineIsItsDefinition) {
    for (uint32_t a : {0u, 1u, 77u, 0xdeadbeefu})
        for (uint32_t b : {0u, 3u, 0xffffffffu}) EXPECT_EQ(hash_combine(a, b), pcg_reference(a ^ (pcg_reference(b) + 0x9e3779b9u)));
    EXPECT_NE(hash_combine(1, 2), hash_combine(2, 1));  // order matters: (x, y) and (y, x) differ
}

TEST(Random, UnitFloatTakesTheTop24BitsExactly) {
    EXPECT_EQ(to_unit_float(0u), 0.0f);
    EXPECT_EQ(to_unit_float(0xffu), 0.0f);  // the low 8 bits do not count
    EXPECT_EQ(to_unit_float(0x100u), 1.0f / 16777216.0f);
    EXPECT_EQ(to_unit_float(0x80000000u), 0.5f);
    EXPECT_EQ(to_unit_float(0xffffffffu), float(16777215.0 / 16777216.0));
    EXPECT_LT(to_unit_float(0xffffffffu), 1.0f);  // never 1
    for (uint32_t bits : {0x12345678u, 0xcafef00du, 0x00000100u, 0xffffff00u}) {
        const double exact = double(bits >> 8) / 16777216.0;
        EXPECT_EQ(double(to_unit_float(bits)), exact) << bits;  // representable: no rounding
    }
}

TEST(Random, Random01IsAPureFunctionOfItsCounters) {
    for (uint32_t x : {0u, 5u, 1919u})
        for (uint32_t s : {0u, 1u, 63u}) {
            const float expected = to_unit_float(hash_combine(hash_combine(hash_combine(x, 7u), s), 3u));
            EXPECT_EQ(random01(x, 7, s, 3), expected);
            EXPECT_EQ(random01(x, 7, s, 3), random01(x, 7, s, 3));
        }
    // Streams, samples and both pixel coordinates each change the number.
    EXPECT_NE(random01(1, 2, 3, 4), random01(1, 2, 3, 5));
    EXPECT_NE(random01(1, 2, 3, 4), random01(1, 2, 4, 4));
    EXPECT_NE(random01(1, 2, 3, 4), random01(2, 2, 3, 4));
    EXPECT_NE(random01(1, 2, 3, 4), random01(1, 3, 3, 4));
}

TEST(Random, Random01IsUniformOnTheUnitInterval) {
    // n values over a 256 x 256 pixel grid: the mean is within 5 standard errors of 1/2
    // (sigma^2 = 1/12 for U[0, 1)), each tenth of [0, 1) holds n/10 within 5 binomial sigmas.
    const int side = 256;
    const double n = double(side) * side;
    double sum = 0.0;
    std::vector<int> bins(10, 0);
    for (uint32_t y = 0; y < uint32_t(side); ++y)
        for (uint32_t x = 0; x < uint32_t(side); ++x) {
            const float r = random01(x, y, 0, 11);
            ASSERT_GE(r, 0.0f);
            ASSERT_LT(r, 1.0f);
            sum += r;
            ++bins[std::min(9, int(r * 10.0f))];
        }
    EXPECT_NEAR(sum / n, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / n));
    const double sigma = std::sqrt(n * 0.1 * 0.9);
    for (int b = 0; b < 10; ++b) EXPECT_NEAR(bins[size_t(b)], n / 10.0, 5.0 * sigma) << "bin " << b;
}

// ---- file_io.h

class FileIo : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = fs::temp_directory_path() / ("obscura_test_core_" + std::to_string(getpid()) + "_" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    static std::string slurp(const fs::path& p) {
        std::ifstream in(p, std::ios::binary);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    }
    std::vector<std::string> entries() const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
        std::sort(out.begin(), out.end());
        return out;
    }
    fs::path dir_;
};

TEST_F(FileIo, WriteTextFileWritesExactlyTheBytes) {
    const fs::path p = dir_ / "a.txt";
    std::string text = "line one\nline two\n";
    text.push_back('\0');
    text += "after a NUL";
    write_text_file(p.string(), text);
    EXPECT_EQ(slurp(p), text);
    EXPECT_EQ(entries(), std::vector<std::string>{"a.txt"});  // no temporary left
    write_text_file(p.string(), "");
    EXPECT_EQ(fs::file_size(p), 0u);
}

TEST_F(FileIo, ReplacingAFileReplacesItWhole) {
    const fs::path p = dir_ / "b.txt";
    write_text_file(p.string(), std::string(100000, 'x'));
    write_text_file(p.string(), "short");
    EXPECT_EQ(slurp(p), "short");  // truncated, not overwritten in place
}

TEST_F(FileIo, TheWriterSeesATemporaryBesideTheTarget) {
    const fs::path p = dir_ / "c.bin";
    std::string seen;
    write_atomically(p.string(), [&](const std::string& temp) {
        seen = temp;
        EXPECT_FALSE(fs::exists(p));  // nothing at the target while writing
        write_file_bytes(temp, "abc", 3);
    });
    EXPECT_EQ(seen, p.string() + ".tmp-" + std::to_string(getpid()));
    EXPECT_EQ(slurp(p), "abc");
    EXPECT_FALSE(fs::exists(seen));
}

TEST_F(FileIo, AFailedWriteLeavesTheOldFileAndNoTemporary) {
    const fs::path p = dir_ / "d.txt";
    write_text_file(p.string(), "old content");
    try {
        write_atomically(p.string(), [&](const std::string& temp) {
            write_file_bytes(temp, "half", 4);
            throw std::runtime_error("disk on fire");
        });
        FAIL() << "no Error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), p.string() + ": could not write: disk on fire");
    }
    EXPECT_EQ(slurp(p), "old content");
    EXPECT_EQ(entries(), std::vector<std::string>{"d.txt"});
}

TEST_F(FileIo, AFailedRenameNamesTheTargetAndLeavesNoTemporary) {
    const fs::path target = dir_ / "occupied";
    fs::create_directories(target / "child");  // rename(file, non-empty folder) fails
    EXPECT_THROW(write_text_file(target.string(), "x"), Error);
    EXPECT_EQ(entries(), std::vector<std::string>{"occupied"});
    EXPECT_TRUE(fs::is_directory(target / "child"));
}

TEST_F(FileIo, WritingIntoAMissingFolderIsAnErrorNamingTheFile) {
    const fs::path p = dir_ / "missing" / "e.txt";
    try {
        write_text_file(p.string(), "x");
        FAIL() << "no Error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind(p.string() + ": could not write: ", 0), 0u) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir_ / "missing"));
}

TEST_F(FileIo, WriteFileBytesReportsTheSystemError) {
    try {
        write_file_bytes((dir_ / "no" / "such").string(), "x", 1);
        FAIL() << "no Error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), std::strerror(ENOENT));
    }
}

TEST_F(FileIo, EnsureOutputDirCreatesParentsAndRefusesFiles) {
    const fs::path nested = dir_ / "x" / "y" / "z";
    ensure_output_dir(nested.string());
    EXPECT_TRUE(fs::is_directory(nested));
    ensure_output_dir(nested.string());  // an existing folder is fine
    const fs::path file = dir_ / "plain";
    write_text_file(file.string(), "f");
    try {
        ensure_output_dir(file.string());
        FAIL() << "no Error";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), file.string() + ": output folder exists and is not a folder");
    }
    EXPECT_THROW(ensure_output_dir((file / "below").string()), Error);  // a file as a parent
}
}  // namespace

// RFC 4648 section 10's test vectors, both ways; the URL-safe alphabet decodes alike (section 5),
// and what the RFC does not allow is refused.
TEST(Encoding, Base64IsRfc4648) {
    const std::pair<std::string, std::string> vectors[] = {
        {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"}, {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="}, {"foobar", "Zm9vYmFy"}};
    for (const auto& [plain, encoded] : vectors) {
        EXPECT_EQ(obscura::base64_encode(reinterpret_cast<const uint8_t*>(plain.data()), plain.size()), encoded);
        std::vector<uint8_t> decoded;
        ASSERT_TRUE(obscura::base64_decode(encoded, decoded)) << encoded;
        EXPECT_EQ(std::string(decoded.begin(), decoded.end()), plain);
    }
    std::vector<uint8_t> standard, url_safe;
    ASSERT_TRUE(obscura::base64_decode("+/+/", standard));
    ASSERT_TRUE(obscura::base64_decode("-_-_", url_safe));
    EXPECT_EQ(standard, url_safe);
    EXPECT_EQ(standard, (std::vector<uint8_t>{0xFB, 0xFF, 0xBF}));
    std::vector<uint8_t> out;
    for (const char* bad : {"Zg=a", "Zg===", "Z g=", "Zm9v!", "Zg="}) EXPECT_FALSE(obscura::base64_decode(bad, out)) << bad;
}

TEST(Encoding, LittleEndianWordsAndTheSrgbCurve) {
    std::vector<uint8_t> bytes;
    obscura::append_u32le(bytes, 0x46546C67u);
    EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "glTF");
    EXPECT_EQ(obscura::read_u32le(bytes.data()), 0x46546C67u);
    // IEC 61966-2-1: the linear segment below 0.04045 (decode) and 0.0031308 (encode), the
    // power segment above; the two meet within rounding at the breakpoints, and 1 maps to 1.
    EXPECT_EQ(obscura::srgb_decode(0.02), 0.02 / 12.92);
    EXPECT_EQ(obscura::srgb_decode(0.5), std::pow(0.555 / 1.055, 2.4));
    EXPECT_NEAR(obscura::srgb_decode(1.0), 1.0, 1e-15);
    EXPECT_EQ(obscura::srgb_encode(0.002f), 12.92f * 0.002f);
    EXPECT_NEAR(obscura::srgb_encode(1.0f), 1.0f, 1e-6f);
    for (double v = 0.0; v <= 1.0; v += 1.0 / 64) EXPECT_NEAR(obscura::srgb_encode(float(obscura::srgb_decode(v))), v, 2e-6) << v;
}
