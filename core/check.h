#pragma once
// Two tiers of errors, as in pbrt-v4's util/check.h:
//  * obscura::Error (core/error.h) is for input the user can fix: a bad file, flag or setting. The
//    command line prints it and exits 2 (1 for a bad command line).
//  * OBSCURA_CHECK / OBSCURA_DCHECK are for programmer errors: a broken invariant between stages,
//    which no input can cause. They print the condition, file and line and abort, so a sanitizer
//    or a debugger stops at the cause. OBSCURA_CHECK is always on; OBSCURA_DCHECK is on unless
//    NDEBUG (the debug and sanitizer builds keep it, the release build drops it).
#include <cstdio>
#include <cstdlib>

namespace obscura::detail {
[[noreturn]] inline void check_failed(const char* condition, const char* message, const char* file, int line) {
    std::fprintf(stderr, "obscura: internal error: %s:%d: check failed: %s%s%s\n", file, line, condition,
                 message[0] ? ": " : "", message);
    std::fflush(stderr);
    std::abort();
}
}  // namespace obscura::detail

// OBSCURA_CHECK(condition) or OBSCURA_CHECK(condition, "what it means"): the message is a C string.
#define OBSCURA_CHECK(condition, ...) \
    ((condition) ? (void)0 : ::obscura::detail::check_failed(#condition, "" __VA_ARGS__, __FILE__, __LINE__))

#ifdef NDEBUG
#define OBSCURA_DCHECK(condition, ...) ((void)0)
#else
#define OBSCURA_DCHECK(condition, ...) OBSCURA_CHECK(condition, __VA_ARGS__)
#endif
