// The command line of `obscura profile` (profile_command.h).
#include "apps/cli/profile_command.h"

namespace obscura {

std::string profile_help() {
    return R"(Usage: obscura profile SCENE [flags]

Renders SCENE with every pipeline (forward, forward-zprepass, deferred) and light-culling mode
(none, tiled, clustered) for each light count and depth complexity, and writes DIR/profile.csv,
profile.json, profile.svg and profile.html. Depth complexity is builtin:spheres' layers=
parameter (grids stacked in depth), seen from a low camera looking along the rows so that the
layers overlap on screen; for other scenes only the scene as it is, from its own camera.

  --out DIR          output folder (default out/profile)
  --size WxH         image size (default 480x270; at most 16384 per side)
  --lights LIST      light counts added with --lights (default 1,4,16,64,256,1024; swept in
                     increasing order, repeats dropped)
  --layers LIST      depth complexities for builtin:spheres (default 1,4)
  --runs N           timed renders per configuration, median reported (default 5; one warm-up
                     before; the nine pipeline x culling configurations of a light count interleaved)
  --order ORDER      triangle submission order: back-to-front (default; the farthest layer first,
                     forward shading's worst case, which a depth pre-pass or deferred avoids)
                     or scene (the scene's own order: builtin:spheres submits front to back)
  --metric M         what is plotted and compared: wall (default; frame time) or cpu (process CPU
                     time of the render, all threads: on a machine shared with other work it
                     measures the work rather than the share of the cores the run was given;
                     use it with --threads 1, where no worker spins)
  --threads N        worker threads (default all cores)
  --quiet            no progress on stderr
  --allow-external-uris  let the scene's URIs name files outside its folder
)";
}

ProfileCommand parse_profile_command(const std::vector<std::string>& args) {
    ProfileCommand c;
    ProfileSettings& s = c.settings;
    CommonOptions common;
    common.out = s.out;
    common.width = s.width;
    common.height = s.height;
    bool layers_set = false;
    ArgReader r(args);
    while (!common.help && r.next()) {
        if (r.is("--lights")) {
            s.lights = parse_int_list("--lights", r.value(), kLightsSetting.lo, kLightsSetting.hi);
        } else if (r.is("--layers")) {
            s.layers = parse_int_list("--layers", r.value(), 1, 64);
            layers_set = true;
        } else if (r.is("--runs")) {
            s.runs = parse_int("--runs", r.value(), 1, 101);
        } else if (r.is("--order")) {
            s.back_to_front = parse_choice("--order", r.value(), {"back-to-front", "scene"}) == "back-to-front";
        } else if (r.is("--metric")) {
            s.cpu_metric = parse_choice("--metric", r.value(), {"wall", "cpu"}) == "cpu";
        } else {
            read_common(r, common, "profile");
        }
    }
    c.help = common.help;
    s.scene = common.scene;
    s.out = common.out;
    s.width = common.width;
    s.height = common.height;
    s.progress = !common.quiet;
    c.threads = common.threads;
    if (c.help) return c;
    if (s.scene.empty()) throw UsageError("profile needs a SCENE (a .gltf/.glb/.obj file or builtin:NAME)");
    if (!is_layered_scene(s.scene)) {
        if (layers_set) throw UsageError("--layers: only builtin:spheres has a depth-complexity parameter (layers=)");
        s.layers = {1};
    }
    return c;
}
}  // namespace obscura
