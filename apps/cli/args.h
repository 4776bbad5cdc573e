#pragma once
// The command line's reading, shared by every `obscura` subcommand (apps/cli/: render and plan,
// study, profile) and the Python module's option checks, so that `--flag value` and
// `--flag=value`, "needs a value" and the number checks behave and read the same everywhere. No
// library header includes it: the libraries take settings structs, built and checked here.
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"

namespace obscura {
// Walks the arguments one flag (or positional) at a time:
//   for (ArgReader r(args); r.next();) { if (r.is("--size")) size = r.value(); ... }
class ArgReader {
public:
    explicit ArgReader(std::vector<std::string> args) : args_(std::move(args)) {}

    // Moves to the next argument; false when there is none. "--flag=value" is split here.
    bool next() {
        if (++i_ >= args_.size()) return false;
        name_ = args_[i_];
        inline_.clear();
        has_inline_ = false;
        const size_t eq = name_.find('=');
        if (name_.rfind("--", 0) == 0 && eq != std::string::npos) {
            inline_ = name_.substr(eq + 1);
            name_ = name_.substr(0, eq);
            has_inline_ = true;
        }
        return true;
    }
    const std::string& name() const { return name_; }  // the flag without "=value", or a positional
    bool is(const char* flag) const { return name_ == flag; }
    bool is_flag() const { return name_.size() > 1 && name_[0] == '-'; }
    bool has_inline_value() const { return has_inline_; }

    // The flag's value: after '=', else the next argument (UsageError when there is none).
    std::string value() {
        if (has_inline_) return inline_;
        if (i_ + 1 >= args_.size()) throw UsageError(name_ + " needs a value");
        return args_[++i_];
    }
    // For flags whose value is optional: the next argument if it exists and `accept` says it is
    // this flag's value (it is then consumed), else nullptr.
    template <class Accept> const std::string* optional_value(Accept&& accept) {
        if (has_inline_) return &inline_;
        if (i_ + 1 < args_.size() && accept(args_[i_ + 1])) return &args_[++i_];
        return nullptr;
    }

private:
    std::vector<std::string> args_;
    size_t i_ = size_t(-1);
    std::string name_, inline_;
    bool has_inline_ = false;
};

inline int parse_int(const std::string& flag, const std::string& v, int lo, int hi) {
    char* end = nullptr;
    long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || x < lo || x > hi)
        throw UsageError(flag + ": expected a whole number from " + std::to_string(lo) + " to " + std::to_string(hi) +
                         ", got '" + v + "'");
    return int(x);
}

inline float parse_float(const std::string& flag, const std::string& v, float lo, float hi) {
    char* end = nullptr;
    float x = std::strtof(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x) || x < lo || x > hi)
        throw UsageError(flag + ": expected a number from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got '" +
                         v + "'");
    return x;
}

// "WxH", each side from 1 to max_side.
inline void parse_size(const std::string& flag, const std::string& v, int max_side, int& width, int& height) {
    const size_t x = v.find('x');
    if (x == std::string::npos) throw UsageError(flag + ": expected WxH, got '" + v + "'");
    width = parse_int(flag, v.substr(0, x), 1, max_side);
    height = parse_int(flag, v.substr(x + 1), 1, max_side);
}

// Removes every occurrence of a flag that takes no value and that every subcommand accepts (such as
// --allow-external-uris); true if there was one.
inline bool take_common_switch(std::vector<std::string>& args, const std::string& flag) {
    bool found = false;
    for (size_t i = 0; i < args.size();) {
        if (args[i] == flag) {
            args.erase(args.begin() + std::ptrdiff_t(i));
            found = true;
        } else {
            ++i;
        }
    }
    return found;
}

// "a,b,c" -> {"a", "b", "c"}.
inline std::vector<std::string> split_list(const std::string& v) {
    std::vector<std::string> out;
    std::stringstream ss(v);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(item);
    return out;
}
}  // namespace obscura
