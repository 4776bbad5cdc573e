// The pass's inputs, flattened once per pass from the G-buffer, the SSDO inputs and the view.
#include "ssao/ssao_internal.h"

#include "gbuffer/gbuffer.h"

namespace obscura::ssao_detail {
AoPassInputs make_pass_inputs(const AoFrameConstants& k, const View& view, const GBuffer& gb, const AoInputs& ssdo) {
    AoPassInputs pass;
    pass.k = &k;
    pass.w = gb.width; pass.h = gb.height;
    pass.fw = float(pass.w); pass.fh = float(pass.h);
    pass.depth = gb.depth.data.data();
    // No second layer to read unless it has the G-buffer's size.
    pass.depth2 = k.layers == 2 && ssdo.depth2 && ssdo.depth2->data.size() == gb.depth.data.size() ? ssdo.depth2->data.data() : nullptr;
    for (int c = 0; c < 3; ++c) {
        pass.normal[c] = gb.normal[c].data.data();
        pass.albedo[c] = gb.albedo[c].data.size() == gb.depth.data.size() ? gb.albedo[c].data.data() : nullptr;
        const Plane<float>* p = ssdo.direct_radiance[c];
        pass.direct[c] = p && p->data.size() == gb.depth.data.size() ? p->data.data() : nullptr;
    }
    pass.ambient = ssdo.ambient;
    pass.bg = gb.background_depth;
    pass.right = view.right; pass.up = view.up; pass.forward = view.forward;
    pass.tan_x = view.tan_half_x; pass.tan_y = view.tan_half_y;
    pass.inv_w2 = 2.0f / float(pass.w); pass.inv_h2 = 2.0f / float(pass.h);
    pass.proj_x = float(pass.w) / (2.0f * view.tan_half_x);
    pass.proj_y = float(pass.h) / (2.0f * view.tan_half_y);
    pass.half_w = 0.5f * float(pass.w); pass.half_h = 0.5f * float(pass.h);
    pass.pixel_scale = view.pixels_per_unit(1.0f);
    pass.max_screen_radius = float(pass.w + pass.h);
    return pass;
}
}  // namespace obscura::ssao_detail
