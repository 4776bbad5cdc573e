"""The lecture's hemisphere SSAO in NumPy, scored against the ray-traced reference beside the
built-in methods with obscura.study(custom=...).

For each pixel: the view-space point p from the depth buffer, the normal n in view space, K points
in the hemisphere around n (radius d, more of them near p), each projected to the screen; a
sample is occluded when the depth buffer there is nearer than the sample point, weighted by a
range check so that geometry far in front of p does not count. O = the weighted fraction.

    PYTHONPATH=build/python /usr/bin/python3 examples/hemisphere_ssao.py [--size 240x135] [--out out/examples]
"""
import argparse
import os

import numpy as np

import obscura


def kernel(k, seed=7):
    """K points in the unit hemisphere (z > 0), scaled so that more lie near the centre."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(k, 3))
    v[:, 2] = np.abs(v[:, 2])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    scale = 0.1 + 0.9 * (np.arange(k) / k) ** 2
    return v * (rng.random((k, 1)) * scale[:, None])


def hemisphere_ssao(Z, N, view, samples=16, bias=0.02):
    """O per pixel (0 = open) from view depth Z (h, w), world normals N (h, w, 3) and an obscura.View."""
    h, w = Z.shape
    radius = view.ao_radius
    covered = Z < view.zfar
    # The view-space point at each pixel centre (obscura's View::unproject).
    xs = ((np.arange(w) + 0.5) / w * 2 - 1) * view.tan_half_x
    ys = (1 - (np.arange(h) + 0.5) / h * 2) * view.tan_half_y
    z = Z.astype(np.float64)
    p = np.stack([xs[None, :] * z, ys[:, None] * z, z], axis=-1)
    n = N.astype(np.float64) @ view.world_to_view.T.astype(np.float64)
    # A tangent frame per pixel, turned by a 4x4 tile of random vectors (the lecture's noise texture).
    rng = np.random.default_rng(3)
    noise = rng.normal(size=(4, 4, 3))
    noise[..., 2] = 0
    rnd = np.tile(noise, (h // 4 + 1, w // 4 + 1, 1))[:h, :w]
    t = rnd - n * np.sum(rnd * n, axis=-1, keepdims=True)
    t /= np.maximum(np.linalg.norm(t, axis=-1, keepdims=True), 1e-12)
    b = np.cross(n, t)
    occlusion = np.zeros((h, w))
    for k in kernel(samples):
        s = p + radius * (t * k[0] + b * k[1] + n * k[2])
        sz = np.maximum(s[..., 2], 1e-6)
        sx = ((s[..., 0] / (sz * view.tan_half_x)) * 0.5 + 0.5) * w
        sy = (0.5 - (s[..., 1] / (sz * view.tan_half_y)) * 0.5) * h
        inside = (sx >= 0) & (sx < w) & (sy >= 0) & (sy < h)
        scene_z = z[np.clip(sy.astype(int), 0, h - 1), np.clip(sx.astype(int), 0, w - 1)]
        occluded = inside & (scene_z < s[..., 2] - bias * radius)
        in_range = np.clip(radius / np.maximum(np.abs(z - scene_z), 1e-9), 0, 1)
        occlusion += occluded * in_range * in_range * (3 - 2 * in_range)  # smoothstep range check
    return np.where(covered, occlusion / samples, 0.0).astype(np.float32)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="240x135")
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--out", default="out/examples")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.split("x"))
    scene = obscura.load_scene("builtin:cornell")
    rows = obscura.study(scene, methods=["hemisphere", "gtao"], samples=[args.samples], size=(w, h),
                         reference_samples=256, runs=1, axes=[], out=os.path.join(args.out, "study-hemisphere"),
                         custom={"numpy-hemisphere": lambda Z, N, view: hemisphere_ssao(Z, N, view, args.samples)})
    for r in rows:
        print(f"{r['method']:>18} {r['samples']:3d} samples: {r['ms']:8.2f} ms  RMSE {r['rmse']:.4f}  bias {r['bias']:+.4f}"
              f"{'  (Pareto)' if r['pareto'] else ''}")
    print(f"plot: {os.path.join(args.out, 'study-hemisphere', 'study.svg')}")


if __name__ == "__main__":
    main()
