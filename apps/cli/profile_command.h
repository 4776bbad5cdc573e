#pragma once
// The command line of `obscura profile SCENE [flags]`, read into the profile's settings.
#include <string>
#include <vector>

#include "apps/cli/checks.h"
#include "profile/profile.h"

namespace obscura {
struct ProfileCommand {
    ProfileSettings settings;  // settings.scene: the SCENE
    int threads = 0;           // 0: all cores
    bool help = false;
};
// args exclude "obscura profile". UsageError on a bad command line.
ProfileCommand parse_profile_command(const std::vector<std::string>& args);
std::string profile_help();
}  // namespace obscura
