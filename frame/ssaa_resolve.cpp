#include "frame/frame.h"

#include <algorithm>

#include "core/parallel.h"
#include "frame/frame_internal.h"
#include "scene/scene.h"

namespace obscura {
using namespace frame_detail;

// The box filter of --ssaa K: each output pixel is the mean of its K x K samples.
void Frame::declare_ssaa_resolve() {
    graph.add_pass(
        "ssaa_resolve",
        [&](PassBuilder& b) {
            b.read(res_.beauty_ss);
            b.write(res_.beauty);
        },
        [this](PassContext& ctx) {
            const PlaneGroup& beauty_ss = ctx.read(res_.beauty_ss);
            const PlaneGroup& beauty = ctx.write(res_.beauty);
            const int k = settings.ssaa, ow = settings.width, oh = settings.height;
            const float inv = 1.0f / float(k * k);
            TileGrid grid(ow, oh);
            parallel_for_tiles(grid, [&](const TileRect& r, int) {
                for (int c = 0; c < 3; ++c)
                    for (int y = r.y0; y < r.y1; ++y)
                        for (int x = r.x0; x < r.x1; ++x) {
                            float sum = 0.0f;  // fixed order: rows of samples, then columns
                            for (int sy = 0; sy < k; ++sy)
                                for (int sx = 0; sx < k; ++sx) sum += beauty_ss[c].at(x * k + sx, y * k + sy);
                            beauty[c].at(x, y) = sum * inv;
                        }
            });
            const uint64_t px = uint64_t(ow) * uint64_t(oh);
            ctx.counter("samples_per_pixel") += uint64_t(k * k);
            ctx.count_read(res_.beauty_ss, px * uint64_t(k * k));
            ctx.count_writes(px);
            if (settings.check_finite)
                for (int c = 0; c < 3; ++c) require_finite(ctx.pass_name(), "beauty", beauty[c]);
        });
}
}  // namespace obscura
