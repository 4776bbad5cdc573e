"""AO error against time for two methods, from obscura.study, plotted with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/ao_error_vs_time.py [--size 240x135] [--out out/examples]
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import obscura


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="240x135")
    ap.add_argument("--scene", default="builtin:colonnade")
    ap.add_argument("--out", default="out/examples")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    scene = obscura.load_scene(args.scene)
    rows = obscura.study(scene, methods=["hbao", "gtao"], samples=[4, 8, 16, 32], size=(w, h), reference_samples=256,
                         runs=3, timing="min", axes=[], out=os.path.join(args.out, "study-two-methods"))
    fig, ax = plt.subplots(figsize=(6, 4))
    for method in ("hbao", "gtao"):
        mine = [r for r in rows if r["method"] == method]
        ax.loglog([r["ms"] for r in mine], [r["rmse"] for r in mine], "o-", label=method)
        for r in mine:
            ax.annotate(str(r["samples"]), (r["ms"], r["rmse"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    front = [r for r in rows if r["pareto"]]
    ax.loglog([r["ms"] for r in front], [r["rmse"] for r in front], "s", mfc="none", ms=11, color="#e0a800",
              label="Pareto front")
    ax.set_xlabel("AO pass time, ms (minimum of 3 runs)")
    ax.set_ylabel("RMSE of O against the ray-traced reference")
    ax.set_title(f"{scene.name}, {w}x{h}")
    ax.legend()
    fig.tight_layout()
    path = os.path.join(args.out, "ao_error_vs_time.png")
    fig.savefig(path, dpi=80)
    print(f"{len(rows)} rows -> {path}")


if __name__ == "__main__":
    main()
