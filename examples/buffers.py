"""Every buffer of the Cornell box, one panel each, with matplotlib.

    PYTHONPATH=build/python /usr/bin/python3 examples/buffers.py [--size 320x240] [--out out/examples]
"""
import argparse
import os

import matplotlib
matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt
import numpy as np

import obscura


def show(frame, name):
    """A displayable picture of one buffer, and how it was mapped."""
    covered = frame.covered
    if name in ("N", "P"):
        v = frame.buffer(name)
        if name == "N":
            return np.clip(v * 0.5 + 0.5, 0, 1) * covered[..., None], "n * 0.5 + 0.5"
        lo, hi = v[covered].min(axis=0), v[covered].max(axis=0)
        return np.clip((v - lo) / np.maximum(hi - lo, 1e-9), 0, 1) * covered[..., None], "bounds -> [0, 1]"
    if name in ("albedo", "specular", "SSDO.direct", "SSDO.indirect"):
        v = frame.buffer(name)
        return np.clip(v / max(float(v.max()), 1e-9), 0, 1), "/ max"
    v = frame.buffer(name).astype(np.float64)
    if name == "Z":
        v = np.where(covered, v, np.nan)  # the background's Z is view.zfar: leave it out of the scale
        return v, "view depth"
    if name == "id":
        return np.where(covered, frame.buffer("id") & 0xffff, np.nan), "material (low 16 bits)"
    return v, name


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--out", default="out/examples")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    scene = obscura.load_scene("builtin:cornell")
    frame = obscura.render(scene, size=args.size, ao="ssdo", buffers=["all"])
    fig, count = figure(scene, frame)
    path = os.path.join(args.out, "buffers.png")
    fig.savefig(path, dpi=80)
    print(f"{count} buffers of {scene.name} -> {path}")


def figure(scene, frame):
    """One panel per buffer the frame produced, and the beauty image; returns (figure, buffer count)."""
    names = [b["name"] for b in obscura.buffer_names()
             if all(e in frame.buffers for e in b["exr_names"])]  # every buffer this frame produced
    cols = 4
    rows = (len(names) + 1 + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows))
    axes = axes.ravel()
    axes[0].imshow(np.clip(frame.beauty / (1 + frame.beauty), 0, 1) ** (1 / 2.2))
    axes[0].set_title("beauty ((x / (1 + x))^(1/2.2))", fontsize=9)
    for ax, name in zip(axes[1:], names):
        picture, how = show(frame, name)
        ax.imshow(picture, cmap="viridis" if picture.ndim == 2 else None, interpolation="nearest")
        ax.set_title(f"{name} ({how})", fontsize=9)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_facecolor("black")  # where a buffer is NaN: the background (Z, id)
    for ax in axes[len(names) + 1:]:
        ax.axis("off")
    fig.suptitle(f"{scene.name}: every buffer ({frame.width}x{frame.height}, ao {frame.stats['ao']['method']})")
    fig.tight_layout()
    return fig, len(names)


if __name__ == "__main__":
    main()
