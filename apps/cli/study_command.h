#pragma once
// The command line of `obscura study [SCENE] [flags]`, read into the study's settings (and by the
// Python module's study(), which passes its keywords through it to check them).
#include <string>
#include <vector>

#include "apps/cli/checks.h"
#include "study/study.h"

namespace obscura {
struct StudyCommand {
    std::string scene;  // default builtin:colonnade
    StudySettings settings;
    int threads = 0;  // 0: all cores
    bool help = false;
    bool all_scenes = false;       // --all-scenes: the built-in and shared scenes, one index page
    bool budget_markdown = false;  // --budget-markdown: the budget table(s) on stdout as Markdown
};
// args exclude "obscura study". UsageError on a bad command line.
StudyCommand parse_study_command(const std::vector<std::string>& args);
std::string study_help();
// Runs what the command asks (one scene, or --all-scenes) and prints the budget table(s) on stdout.
void run_study_command(const StudyCommand& c);
}  // namespace obscura
