#include "shading/surface.h"

#include <algorithm>
#include <cmath>

namespace obscura {
SurfacePoint surface_point(const View& view, int x, int y, const FragmentAttributes& a, bool has_normal, bool has_specular) {
    SurfacePoint s;
    float p[3];
    camera_relative_position(view, float(x) + 0.5f, float(y) + 0.5f, a.depth, p);
    s.position = vec3(p[0], p[1], p[2]);
    s.normal = has_normal ? a.normal : vec3(0.0f);
    s.diffuse = a.albedo;
    s.specular = has_specular ? a.specular : vec3(0.0f);
    s.shininess = has_specular ? a.shininess : 1.0f;
    s.emission = a.emission;
    s.baked_occlusion = a.occlusion;
    return s;
}
}  // namespace obscura
