#!/usr/bin/env python3
"""Two `obscura` binaries on the same AO frames, interleaved (A B A B ...), per pass.

Usage: bench/ao_passes_ab.py OLD_BINARY NEW_BINARY [--rounds N] [--size WxH] [--threads N]

For a restructuring that must not slow anything (issue 24's AO passes), compare the binary of
the starting commit with the new one: each round renders every configuration once with each
binary, alternating which goes first, so load on a shared machine falls on both alike. Per
configuration it prints the median of the whole render and of every pass, old and new, and the
ratio new / old. Passes whose names differ between the two (one AO pass split into several)
are compared as one group: "AO, all passes" sums every pass named ao.*, rasterize.band and
direct_light in each run. Read the ratios, not the absolute times, and name the CPU beside them
(the script prints lscpu's model name).
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile

CONFIGS = [
    ("gtao", ["--ao", "gtao"]),
    ("gtao half", ["--ao", "gtao", "--ao-resolution", "half"]),
    ("gtao band auto", ["--ao", "gtao", "--ao-guard-band", "auto"]),
    ("gtao 2 layers", ["--ao", "gtao", "--ao-layers", "2"]),
    ("hbao", ["--ao", "hbao"]),
    ("ssdo", ["--ao", "ssdo"]),
    ("hybrid", ["--ao", "hybrid"]),
    ("raytraced 16", ["--ao", "raytraced", "--ao-samples", "16"]),
]
AO_GROUP = "AO, all passes"


def is_ao_pass(name):
    return name.startswith("ao.") or name in ("rasterize.band", "direct_light")


def run(binary, scene, size, threads, extra, out):
    cmd = [binary, "render", scene, "--size", size, "--quiet", "--out", out] + extra
    if threads:
        cmd += ["--threads", str(threads)]
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "stats.json")) as f:
        stats = json.load(f)
    times = {"render": stats["render_ms"]}
    times[AO_GROUP] = sum(p["ms"] for p in stats["passes"] if is_ao_pass(p["name"]))
    for p in stats["passes"]:
        times[p["name"]] = times.get(p["name"], 0.0) + p["ms"]
    return times


def cpu_model():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--scene", default="builtin:colonnade")
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    samples = {(c, w): [] for c, _ in CONFIGS for w in ("old", "new")}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.rounds):
            for c, extra in CONFIGS:
                order = [("old", a.old), ("new", a.new)]
                if r % 2:
                    order.reverse()
                for which, binary in order:
                    samples[(c, which)].append(run(binary, a.scene, a.size, a.threads, extra, tmp))
    print(f"{a.scene} at {a.size}, {a.rounds} interleaved rounds, medians in ms; CPU: {cpu_model()}, {os.cpu_count()} cores")
    print()
    print("| configuration | pass | old ms | new ms | new / old |")
    print("|---|---|---:|---:|---:|")
    for c, _ in CONFIGS:
        old, new = samples[(c, "old")], samples[(c, "new")]
        names = ["render", AO_GROUP] + sorted(set(old[0]) & set(new[0]) - {"render", AO_GROUP})
        for n in names:
            mo = statistics.median(t[n] for t in old)
            mn = statistics.median(t[n] for t in new)
            if n not in ("render", AO_GROUP) and mo < 0.05 and mn < 0.05:
                continue  # passes too short to time
            ratio = mn / mo if mo > 0 else float("nan")
            print(f"| {c} | {n} | {mo:.2f} | {mn:.2f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
