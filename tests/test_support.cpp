#include "test_support.h"

#include <fstream>
#include <sstream>

namespace obscura::testing {
std::string shared_dir() {
    std::error_code ec;
    if (std::filesystem::is_directory(OBSCURA_SHARED_DIR "/scenes", ec)) return OBSCURA_SHARED_DIR;
    return {};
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
