#pragma once
// Helpers shared by the tests: where ../shared is, and skipping cleanly where it is absent.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace obscura::testing {
// The ../shared folder beside the repo, or "" when it is absent.
std::string shared_dir();
}  // namespace obscura::testing

// Skips the test, saying why, when ../shared is absent.
#define OBSCURA_REQUIRE_SHARED()                                                                  \
    do {                                                                                          \
        if (obscura::testing::shared_dir().empty())                                               \
            GTEST_SKIP() << "../shared is absent (looked in " OBSCURA_SHARED_DIR "); skipping";   \
    } while (0)
