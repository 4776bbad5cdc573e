#!/usr/bin/env python3
"""The measurement behind the default AO radius (frame/scene_effects.h, kDefaultAoRadiusFraction).

For each scene of `obscura study --all-scenes` and each candidate fraction f, renders the ray-traced
AO (the study's reference, no other method) with radius f * R, R the scene's bounding-sphere
radius, and prints a Markdown table: the mean O over covered pixels and the fraction of covered
pixels with O > 0.05. A good default carries signal (many pixels above 0.05) without darkening
everything (mean O well under 0.5). The radius the scene's own extras ask for is listed where it
has one.

    python3 bench/radius_survey.py [--obscura build/bin/obscura] [--shared ../shared] [--size 240x135] [--samples 256]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

SCENES = [("builtin:colonnade", "colonnade"), ("builtin:cornell", "cornell"), ("builtin:spheres", "spheres"),
          ("scenes/DamagedHelmet/glTF/DamagedHelmet.gltf", "DamagedHelmet"), ("scenes/FZKHaus/FZKHaus.glb", "FZKHaus"),
          ("scenes/StanfordBunny/stanford-bunny.obj", "StanfordBunny"),
          ("scenes/CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", "CesiumMilkTruck")]
FRACTIONS = [0.02, 0.05, 0.1, 0.2]


def study(obscura, spec, out, size, samples, radius=None):
    cmd = [obscura, "study", spec, "--methods", "raytraced", "--raytraced-samples", "1", "--runs", "1", "--axes", "none",
           "--reference-samples", str(samples), "--size", size, "--quiet", "--out", out]
    if radius is not None:
        cmd += ["--ao-radius", "%.9g" % radius]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "study.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--obscura", default="build/bin/obscura")
    ap.add_argument("--shared", default=os.environ.get("OBSCURA_SHARED_DIR", "../shared"))
    ap.add_argument("--size", default="240x135")
    ap.add_argument("--samples", type=int, default=256)
    a = ap.parse_args()
    print("| scene | R | extras radius | " + " | ".join("f = %g: radius, mean O, O > 0.05" % f for f in FRACTIONS) + " |")
    print("|---|---|---|" + "---|" * len(FRACTIONS))
    with tempfile.TemporaryDirectory() as tmp:
        for spec, name in SCENES:
            if not spec.startswith("builtin:"):
                spec = os.path.join(a.shared, spec)
                if not os.path.isfile(spec):
                    print("radius_survey: skipping %s (absent)" % spec, file=sys.stderr)
                    continue
            base = study(a.obscura, spec, os.path.join(tmp, name), a.size, 1)
            R = base["bounding_sphere_radius"]
            extras = "%g" % base["radius"] if base["radius_source"] == "scene extras" else "none"
            cells = []
            for f in FRACTIONS:
                j = study(a.obscura, spec, os.path.join(tmp, name), a.size, a.samples, f * R)
                ref = j["reference"]
                cells.append("%.3g, %.3f, %.0f%%" % (f * R, ref["mean_ao"], 100 * ref["over_0.05"]))
            print("| %s | %.4g | %s | %s |" % (name, R, extras, " | ".join(cells)), flush=True)


if __name__ == "__main__":
    main()
