#pragma once
// obscura profile: forward against deferred over light count and depth complexity (apps/profile.cpp).
#include <string>
#include <vector>

#include "core/args.h"

namespace obscura {
using ProfileUsageError = UsageError;  // core/args.h: a bad command line, exit code 1
// args: everything after "profile". Throws ProfileUsageError on a bad command line, Error on bad input.
int run_profile_command(const std::vector<std::string>& args);
}  // namespace obscura
