// libFuzzer target for the command line's reader (apps/cli/args.h): the input is split at NUL and
// newline bytes into arguments, which are read as `obscura render` reads them (--flag value and
// --flag=value, optional values, whole numbers, numbers, sizes, lists, and the AO method, pipeline
// and light-culling names). Any argument list must be read or refused with UsageError/Error, and
// every value that is accepted must lie inside the range it was checked against.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "apps/cli/args.h"
#include "core/error.h"
#include "frame/frame.h"
#include "fuzz_support.h"

using namespace obscura;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    std::vector<std::string> args(1);
    for (size_t i = 0; i < size && args.size() <= 64; ++i) {
        const char c = char(data[i]);
        if (c == '\0' || c == '\n') args.emplace_back();
        else args.back() += c;
    }
    try {
        for (ArgReader r(args); r.next();) {
            const std::string flag = r.name();
            if (r.is("--size")) {
                int w = 0, h = 0;
                parse_size(flag, r.value(), 16384, w, h);
                if (w < 1 || h < 1 || w > 16384 || h > 16384) fuzz::finding("--size accepted " + std::to_string(w) + "x" + std::to_string(h));
            } else if (r.is("--threads") || r.is("--ao-samples")) {
                const int v = parse_int(flag, r.value(), 1, 1024);
                if (v < 1 || v > 1024) fuzz::finding(flag + " accepted " + std::to_string(v));
            } else if (r.is("--ao-radius") || r.is("--ambient")) {
                const float v = parse_float(flag, r.value(), 0.0f, 1e30f);
                if (!std::isfinite(v) || v < 0.0f || v > 1e30f) fuzz::finding(flag + " accepted " + std::to_string(v));
            } else if (r.is("--buffers")) {
                const std::string* list = r.optional_value([](const std::string& v) { return !v.empty() && v[0] != '-'; });
                if (list) split_list(*list);
            } else if (r.is("--ao")) {
                parse_ao_method(r.value());
            } else if (r.is("--pipeline")) {
                parse_pipeline(r.value());
            } else if (r.is("--light-culling")) {
                parse_light_culling(r.value());
            } else if (r.has_inline_value() && !r.is_flag()) {
                fuzz::finding("'" + flag + "' has an inline value but is not a flag");
            }
        }
    } catch (const Error&) {
        // UsageError or a bad name: a clear refusal.
    }
    return 0;
}
