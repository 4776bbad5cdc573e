#include "core/error.h"

namespace obscura {
void fail(const std::string& file, const std::string& problem) { throw Error(file + ": " + problem); }
}  // namespace obscura
