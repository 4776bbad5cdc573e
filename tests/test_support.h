#pragma once
// Helpers shared by the tests: where ../shared is, and skipping cleanly where it is absent.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace obscura::testing {
// The ../shared folder beside the repo, or "" when it is absent.
std::string shared_dir();

// One case of the Khronos glTF validator's sample set, a row of its INDEX.md:
// "|file|errors|warnings|error codes|warning codes|" (rows whose error count is not a number are skipped).
struct ValidatorCase {
    std::string file;   // relative to the folder of INDEX.md
    int errors = 0;     // as reported by the Khronos validator
    std::string codes;  // its error codes, space separated
};
std::vector<ValidatorCase> read_validator_index(const std::filesystem::path& index);
}  // namespace obscura::testing

// Skips the test, saying why, when ../shared is absent.
#define OBSCURA_REQUIRE_SHARED()                                                                  \
    do {                                                                                          \
        if (obscura::testing::shared_dir().empty())                                               \
            GTEST_SKIP() << "../shared is absent (looked in " OBSCURA_SHARED_DIR "); skipping";   \
    } while (0)
