#pragma once
// The one exception type for problems the user can fix (bad input, bad flags, I/O). The CLI
// prints its message as "obscura: error: <message>" and exits non-zero; nothing else is caught.
#include <stdexcept>
#include <string>

namespace obscura {
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// A bad command line, or a caller's option out of range (exit code 1, Python's ValueError), as
// opposed to bad input or output (Error, exit code 2). Here, not beside the flag reader
// (apps/cli/args.h), because a library also refuses a caller's options with it (study/'s custom
// estimator names).
struct UsageError : Error {
    using Error::Error;
};
// Error whose message starts with the file it is about: "<file>: <problem>".
[[noreturn]] void fail(const std::string& file, const std::string& problem);
}  // namespace obscura
