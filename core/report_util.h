#pragma once
// Small pieces the report writers share (study/ and profile/: CSV, JSON, SVG, HTML), one copy each.
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace obscura {
// The median of v (the mean of the middle two for an even count); 0 for none.
inline double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// Text for HTML and SVG, in elements and in double-quoted attributes alike: & < > and ".
inline std::string html_escape(const std::string& s) {
    std::string o;
    for (char c : s) {
        if (c == '&') o += "&amp;";
        else if (c == '<') o += "&lt;";
        else if (c == '>') o += "&gt;";
        else if (c == '"') o += "&quot;";
        else o += c;
    }
    return o;
}

// The worker threads a report states: the current task arena's, under any process-wide limit
// (the command line's --threads is a tbb::global_control, which the arena's own figure ignores).
inline int report_threads() {
    return std::min(tbb::this_task_arena::max_concurrency(),
                    int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
}

// One number through a printf format, as a string.
inline std::string format_number(const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return buf;
}
}  // namespace obscura
