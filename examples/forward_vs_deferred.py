"""Forward against deferred shading as the light count grows: frame time from each frame's stats.

    PYTHONPATH=build/python /usr/bin/python3 examples/forward_vs_deferred.py [--size 320x180] [--out out/examples]
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import obscura


def frame_ms(scene, runs=3, **kw):
    """The smallest sum of pass times over a few renders (interference on a busy machine only adds)."""
    return min(sum(p["ms"] for p in obscura.render(scene, **kw).stats["passes"]) for _ in range(runs))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--lights", default="0,16,64,256")
    ap.add_argument("--out", default="out/examples")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    scene = obscura.load_scene("builtin:colonnade")
    counts = [int(n) for n in args.lights.split(",")]
    fig, ax = plt.subplots(figsize=(6, 4))
    for pipeline in ("deferred", "forward", "forward-zprepass"):
        for culling in ("none", "clustered"):
            ms = [frame_ms(scene, size=args.size, pipeline=pipeline, lights=n, light_culling=culling) for n in counts]
            ax.plot(counts, ms, "o-" if culling == "none" else "s--", label=f"{pipeline}, culling {culling}")
            print(f"{pipeline:>17}, culling {culling:>9}: " + "  ".join(f"{n} lights {t:.1f} ms" for n, t in zip(counts, ms)))
    ax.set_xscale("symlog", linthresh=8)
    ax.set_xlabel("added point lights (lights=N)")
    ax.set_ylabel("frame time, ms (sum of passes)")
    ax.set_title(f"{scene.name}, {args.size}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(args.out, "forward_vs_deferred.png")
    fig.savefig(path, dpi=80)
    print(f"-> {path}")


if __name__ == "__main__":
    main()
