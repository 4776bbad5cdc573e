#pragma once
// Shared by the fuzz targets: a private temporary folder for inputs that must be files, and a
// finding that names itself (abort, so libFuzzer keeps the input and the replay ctest fails).
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

namespace obscura::fuzz {
inline const std::string& work_dir() {
    static const std::string dir = [] {
        const char* tmp = std::getenv("TMPDIR");
        std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/obscura_fuzz_XXXXXX";
        if (!mkdtemp(templ.data())) {
            std::perror("mkdtemp");
            std::abort();
        }
        return templ;
    }();
    return dir;
}

inline void write_file(const std::string& path, const void* data, size_t size) {
    FILE* f = std::fopen(path.c_str(), "wb");
    if (!f) std::abort();
    if (size && std::fwrite(data, 1, size, f) != size) std::abort();
    std::fclose(f);
}

[[noreturn]] inline void finding(const std::string& what) {
    std::fprintf(stderr, "fuzz finding: %s\n", what.c_str());
    std::abort();
}
}  // namespace obscura::fuzz
