#pragma once
// obscura profile: forward against deferred over light count and depth complexity (apps/profile.cpp).
#include <stdexcept>
#include <string>
#include <vector>

namespace obscura {
struct ProfileUsageError : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// args: everything after "profile". Throws ProfileUsageError on a bad command line, Error on bad input.
int run_profile_command(const std::vector<std::string>& args);
}  // namespace obscura
