#pragma once
// The one exception type for problems the user can fix (bad input, bad flags, I/O). The CLI
// prints its message as "obscura: error: <message>" and exits non-zero; nothing else is caught.
#include <stdexcept>
#include <string>

namespace obscura {
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};
// Error whose message starts with the file it is about: "<file>: <problem>".
[[noreturn]] void fail(const std::string& file, const std::string& problem);
}  // namespace obscura
