#include "test_support.h"

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

namespace obscura::testing {
std::string shared_dir_looked_in() {
    const char* env = std::getenv("OBSCURA_SHARED_DIR");
    return env && *env ? env : OBSCURA_SHARED_DIR;
}

std::string shared_dir() {
    std::error_code ec;
    const std::string dir = shared_dir_looked_in();
    if (std::filesystem::is_directory(dir + "/scenes", ec)) return dir;
    return {};
}

bool required_by_environment(const char* variable) {
    const char* v = std::getenv(variable);
    return v && *v && std::strcmp(v, "0") != 0;
}

std::vector<ValidatorCase> read_validator_index(const std::filesystem::path& index) {
    std::vector<ValidatorCase> cases;
    std::ifstream in(index);
    std::string line;
    while (std::getline(in, line)) {
        if (line.size() < 2 || line[0] != '|' || line.rfind("|---", 0) == 0 || line.rfind("| file", 0) == 0) continue;
        std::vector<std::string> cells;
        std::stringstream ss(line.substr(1));
        std::string cell;
        while (std::getline(ss, cell, '|')) cells.push_back(cell);
        if (cells.size() < 4) continue;
        ValidatorCase c;
        c.file = cells[0];
        try {
            c.errors = std::stoi(cells[1]);
        } catch (...) {
            continue;
        }
        c.codes = cells[3];
        cases.push_back(c);
    }
    return cases;
}
}  // namespace obscura::testing
