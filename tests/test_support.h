#pragma once
// Helpers shared by the tests: where ../shared is, and skipping cleanly where it is absent, unless
// the environment requires it (CI sets OBSCURA_REQUIRE_SHARED=1 and OBSCURA_REQUIRE_BROWSER=1, so
// a run with the scenes or Chromium missing fails instead of passing by skipping).
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace obscura::testing {
// The ../shared folder beside the repo (or the environment's OBSCURA_SHARED_DIR), or "" when it
// has no scenes/ folder.
std::string shared_dir();
std::string shared_dir_looked_in();  // where shared_dir() looks

// One case of the Khronos glTF validator's sample set, a row of its INDEX.md:
// "|file|errors|warnings|error codes|warning codes|" (rows whose error count is not a number are skipped).
struct ValidatorCase {
    std::string file;   // relative to the folder of INDEX.md
    int errors = 0;     // as reported by the Khronos validator
    std::string codes;  // its error codes, space separated
};
std::vector<ValidatorCase> read_validator_index(const std::filesystem::path& index);

// True when the environment variable is set to anything but "" or "0".
bool required_by_environment(const char* variable);

// The sRGB transfer function (IEC 61966-2-1 sections 5.2 and 5.3), written here from the standard
// so that the tests' expected values do not come from the code they check (core/encoding.h).
inline double srgb_eotf(double v) { return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4); }
inline double srgb_oetf(double l) { return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055; }
}  // namespace obscura::testing

// Skips the test saying why, or fails it saying why when the environment variable requires what
// is missing. `why` may be a stream expression (a << b).
#define OBSCURA_SKIP_UNLESS_REQUIRED(variable, why)                                               \
    do {                                                                                          \
        if (obscura::testing::required_by_environment(variable))                                  \
            FAIL() << why << " (" variable " is set, so this is a failure, not a skip)";          \
        GTEST_SKIP() << why << "; skipping (set " variable "=1 to make this a failure)";          \
    } while (0)

// Skips the test (fails it under OBSCURA_REQUIRE_SHARED=1), saying why, when ../shared is absent.
#define OBSCURA_REQUIRE_SHARED()                                                                  \
    do {                                                                                          \
        if (obscura::testing::shared_dir().empty())                                               \
            OBSCURA_SKIP_UNLESS_REQUIRED("OBSCURA_REQUIRE_SHARED", "../shared is absent (looked in "  \
                                         << obscura::testing::shared_dir_looked_in() << ")");     \
    } while (0)
// The same for one file or folder of ../shared (PATH: a std::filesystem::path or string).
#define OBSCURA_REQUIRE_SHARED_PATH(path)                                                         \
    do {                                                                                          \
        OBSCURA_REQUIRE_SHARED();                                                                 \
        if (!std::filesystem::exists(path))                                                       \
            OBSCURA_SKIP_UNLESS_REQUIRED("OBSCURA_REQUIRE_SHARED", (path) << " is absent");       \
    } while (0)

// A test that cannot run on this machine for lack of hardware or privilege (a CPU without AVX-512,
// a process without root) skips with one line that starts with this marker and names what is
// lacking. .ci/run allows such skips (CI may run on any x86-64 machine) and counts them by name;
// any other skip fails CI. The marker is fixed: .ci/check_skips.py looks for it.
#define OBSCURA_LACK_SKIP_MARKER "[obscura: skipped for lack of "
// `what` is a string literal ("AVX-512", "root"); `why` may be a stream expression.
#define OBSCURA_SKIP_FOR_LACK_OF(what, why) GTEST_SKIP() << OBSCURA_LACK_SKIP_MARKER what "] " << why
