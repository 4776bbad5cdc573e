#include "test_support.h"

namespace obscura::testing {
std::string shared_dir() {
    std::error_code ec;
    if (std::filesystem::is_directory(OBSCURA_SHARED_DIR "/scenes", ec)) return OBSCURA_SHARED_DIR;
    return {};
}
}  // namespace obscura::testing
