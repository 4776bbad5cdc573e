#include "shading/light_culling.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/parallel.h"
#include "scene/scene.h"

namespace obscura {
LightCulling parse_light_culling(const std::string& name) {
    if (name == "none") return LightCulling::None;
    if (name == "tiled") return LightCulling::Tiled;
    if (name == "clustered") return LightCulling::Clustered;
    throw Error("--light-culling: unknown mode '" + name + "' (valid: none, tiled, clustered)");
}
const char* light_culling_name(LightCulling c) {
    switch (c) {
        case LightCulling::Tiled: return "tiled";
        case LightCulling::Clustered: return "clustered";
        default: return "none";
    }
}

int LightLists::slice_of(float z) const {
    if (!(z > slice_near)) return 0;
    float s = std::log(z / slice_near) * slice_scale;
    if (!(s < float(slices - 1))) return slices - 1;
    return std::max(0, int(s));
}

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();

// A light as culling sees it: view-space centre and a conservative radius; `always` for lights
// without a finite range (directional, range 0), which every cell keeps.
struct CullLight { vec3 c; float r; bool always; };

std::vector<CullLight> cull_lights(const View& view, const std::vector<ShadingLight>& lights) {
    std::vector<CullLight> out;
    for (const ShadingLight& l : lights) {
        CullLight cl{vec3(0.0f), 0.0f, true};
        if (l.type != LightType::Directional && l.range > 0.0f && std::isfinite(l.range) && all_finite(l.position)) {
            cl.c = view.to_view(l.position);
            float extent = std::abs(cl.c.x) + std::abs(cl.c.y) + std::abs(cl.c.z) + l.range;
            cl.r = l.range * 1.001f + 1e-5f * extent;  // rounding margin: conservative, never tight
            cl.always = false;
        }
        out.push_back(cl);
    }
    return out;
}

// The frustum of a screen rectangle [x0, x1] x [y0, y1] (pixels, y down) between depths z0 and z1.
struct CellFrustum {
    vec3 n[4];   // inward plane normals through the eye (unit)
    float z0, z1;
};
CellFrustum cell_frustum(const View& view, float x0, float x1, float y0, float y1) {
    // Slopes: x/z at the left and right edges, y/z at the bottom and top edges (view y up).
    float ax0 = (x0 / float(view.width) * 2.0f - 1.0f) * view.tan_half_x;
    float ax1 = (x1 / float(view.width) * 2.0f - 1.0f) * view.tan_half_x;
    float ay_top = (1.0f - y0 / float(view.height) * 2.0f) * view.tan_half_y;
    float ay_bottom = (1.0f - y1 / float(view.height) * 2.0f) * view.tan_half_y;
    CellFrustum f;
    f.n[0] = glm::normalize(vec3(1.0f, 0.0f, -ax0));       // x >= ax0 z
    f.n[1] = glm::normalize(vec3(-1.0f, 0.0f, ax1));       // x <= ax1 z
    f.n[2] = glm::normalize(vec3(0.0f, 1.0f, -ay_bottom)); // y >= ay_bottom z
    f.n[3] = glm::normalize(vec3(0.0f, -1.0f, ay_top));    // y <= ay_top z
    f.z0 = 0.0f;
    f.z1 = kInf;
    return f;
}
inline bool touches_sides(const CellFrustum& f, const CullLight& l) {
    for (int k = 0; k < 4; ++k)
        if (glm::dot(f.n[k], l.c) < -l.r) return false;
    return true;
}
inline bool touches_depth(float z0, float z1, const CullLight& l) { return l.c.z + l.r >= z0 && l.c.z - l.r <= z1; }

// Concatenates per-cell lists (built in parallel, one task per row of tiles) in cell order.
void concatenate(std::vector<std::vector<uint32_t>>& rows, const std::vector<std::vector<uint32_t>>& row_counts,
                 LightLists& out) {
    out.begin.assign(1, 0);
    out.lights.clear();
    for (size_t r = 0; r < rows.size(); ++r) {
        uint32_t at = 0;
        for (uint32_t n : row_counts[r]) {
            out.lights.insert(out.lights.end(), rows[r].begin() + at, rows[r].begin() + at + n);
            at += n;
            out.begin.push_back(uint32_t(out.lights.size()));
        }
    }
}

void finish_stats(const LightLists& lists, CullStats& stats) {
    stats.cells += lists.cells();
    stats.list_entries += lists.lights.size();
    for (size_t c = 0; c < lists.cells(); ++c) stats.cells_empty += lists.begin[c] == lists.begin[c + 1] ? 1 : 0;
}
}  // namespace

LightLists build_tiled_light_lists(const View& view, const std::vector<ShadingLight>& lights, const Plane<float>* depth,
                                   float background_depth, CullStats& stats) {
    LightLists out;
    out.mode = LightCulling::Tiled;
    out.width = view.width;
    out.height = view.height;
    out.tile = kLightTileSize;
    out.tiles_x = (view.width + out.tile - 1) / out.tile;
    out.tiles_y = (view.height + out.tile - 1) / out.tile;
    out.light_count = uint32_t(lights.size());
    const std::vector<CullLight> cl = cull_lights(view, lights);
    std::vector<std::vector<uint32_t>> rows(size_t(out.tiles_y)), counts(size_t(out.tiles_y));
    std::vector<uint64_t> tests(size_t(out.tiles_y), 0);
    parallel_for_each_index(out.tiles_y, [&](int ty) {
        auto& list = rows[size_t(ty)];
        auto& count = counts[size_t(ty)];
        for (int tx = 0; tx < out.tiles_x; ++tx) {
            int x0 = tx * out.tile, y0 = ty * out.tile;
            int x1 = std::min(x0 + out.tile, view.width), y1 = std::min(y0 + out.tile, view.height);
            float z0 = 0.0f, z1 = kInf;
            if (depth) {
                z0 = kInf;
                z1 = -kInf;
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) {
                        float z = depth->data[size_t(y) * size_t(view.width) + size_t(x)];
                        if (!(z < background_depth)) continue;
                        z0 = std::min(z0, z);
                        z1 = std::max(z1, z);
                    }
                if (z0 > z1) {  // nothing covered: nothing is shaded here
                    count.push_back(0);
                    continue;
                }
            }
            CellFrustum f = cell_frustum(view, float(x0), float(x1), float(y0), float(y1));
            uint32_t n = 0;
            for (uint32_t li = 0; li < cl.size(); ++li) {
                const CullLight& l = cl[li];
                bool keep = l.always;
                if (!keep) {
                    ++tests[size_t(ty)];
                    keep = touches_depth(z0, z1, l) && touches_sides(f, l);
                }
                if (keep) {
                    list.push_back(li);
                    ++n;
                }
            }
            count.push_back(n);
        }
    });
    concatenate(rows, counts, out);
    for (uint64_t t : tests) stats.sphere_tests += t;
    finish_stats(out, stats);
    return out;
}

LightLists build_clustered_light_lists(const View& view, const std::vector<ShadingLight>& lights, float z_near,
                                       float z_far, CullStats& stats) {
    LightLists out;
    out.mode = LightCulling::Clustered;
    out.width = view.width;
    out.height = view.height;
    out.tile = kClusterTileSize;
    out.tiles_x = (view.width + out.tile - 1) / out.tile;
    out.tiles_y = (view.height + out.tile - 1) / out.tile;
    out.slices = kClusterSlices;
    out.light_count = uint32_t(lights.size());
    // The depth range is clamped so that log(z_far / z_near) is finite and positive: a far plane of
    // 1e38 over a near plane of 1e-6 would overflow the ratio to infinity, the slice scale to 0
    // and the slice bounds below to 0/0. 1e30 is far beyond any real range (ordinary scenes keep
    // their exact float bits) and keeps every bound representable.
    if (!(z_near >= 1e-6f)) z_near = 1e-6f;
    if (!(z_near <= 1e30f)) z_near = 1e30f;
    z_far = std::max(z_far, z_near * 1.001f);
    if (!(z_far / z_near <= 1e30f)) z_far = std::min(z_near * 1e30f, std::numeric_limits<float>::max());
    out.slice_near = z_near;
    out.slice_scale = float(out.slices) / std::log(z_far / z_near);
    // Slice k covers [z_near (z_far/z_near)^(k/S), z_near (z_far/z_near)^((k+1)/S)], widened by
    // 1e-3 either way so that the float slice_of() never puts a depth outside its slice's bounds;
    // slice 0 reaches down to 0 and the last one up to infinity (depths outside the range clamp).
    std::vector<float> lo(size_t(out.slices)), hi(size_t(out.slices));
    for (int k = 0; k < out.slices; ++k) {
        lo[size_t(k)] = k == 0 ? 0.0f : z_near * std::exp(float(k) / out.slice_scale) * (1.0f - 1e-3f);
        hi[size_t(k)] = k == out.slices - 1 ? kInf : z_near * std::exp(float(k + 1) / out.slice_scale) * (1.0f + 1e-3f);
    }
    const std::vector<CullLight> cl = cull_lights(view, lights);
    std::vector<std::vector<uint32_t>> rows(size_t(out.tiles_y)), counts(size_t(out.tiles_y));
    std::vector<uint64_t> tests(size_t(out.tiles_y), 0);
    parallel_for_each_index(out.tiles_y, [&](int ty) {
        auto& list = rows[size_t(ty)];
        auto& count = counts[size_t(ty)];
        std::vector<uint32_t> tile_list;
        for (int tx = 0; tx < out.tiles_x; ++tx) {
            int x0 = tx * out.tile, y0 = ty * out.tile;
            int x1 = std::min(x0 + out.tile, view.width), y1 = std::min(y0 + out.tile, view.height);
            CellFrustum f = cell_frustum(view, float(x0), float(x1), float(y0), float(y1));
            tile_list.clear();
            for (uint32_t li = 0; li < cl.size(); ++li) {
                if (!cl[li].always) ++tests[size_t(ty)];
                if (cl[li].always || touches_sides(f, cl[li])) tile_list.push_back(li);
            }
            for (int k = 0; k < out.slices; ++k) {
                uint32_t n = 0;
                for (uint32_t li : tile_list) {
                    const CullLight& l = cl[li];
                    if (!l.always) ++tests[size_t(ty)];
                    if (l.always || touches_depth(lo[size_t(k)], hi[size_t(k)], l)) {
                        list.push_back(li);
                        ++n;
                    }
                }
                count.push_back(n);
            }
        }
    });
    concatenate(rows, counts, out);
    for (uint64_t t : tests) stats.sphere_tests += t;
    finish_stats(out, stats);
    return out;
}

void scene_depth_range(const Scene& scene, const View& view, float& z_near, float& z_far) {
    dvec3 lo, hi;
    scene.bounds(lo, hi);
    float mn = kInf, mx = 0.0f;
    for (int c = 0; c < 8; ++c) {
        dvec3 p((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z);
        float z = view.to_view(view.relative(p)).z;
        mn = std::min(mn, z);
        mx = std::max(mx, z);
    }
    z_near = std::max(mn, view.znear);
    z_far = std::min(std::max(mx, z_near * 1.01f), view.zfar);
    if (!(z_far > z_near)) z_far = z_near * 1.01f;
}
}  // namespace obscura
