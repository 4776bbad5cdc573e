#!/usr/bin/env python3
"""What each frame-graph rule saves: time and bytes of the planned frame against the same frame
with the rule's culled work forced back on.

For each rule, `obscura render` runs the planned frame and the frame with exactly what the rule
culls asked for as targets (or every pass, --no-cull), interleaved (A B A B ...) for several
rounds, and a markdown table gets the median frame times (the frame graph's execute, not file
output), the bytes allocated, and the passes the plan culled. Usage, from the repo root:

    python3 bench/culling_savings.py [--obscura build/bin/obscura] [--rounds 5] [--out bench/culling-results.md]
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

# (what the rule culls, scene, flags of both runs, flags that force the culled work back on).
CASES = [
    ("buffers nobody asked for: P, id, overdraw", "builtin:colonnade", [], ["--buffers", "P,id,overdraw"]),
    ("no specular material: specular, shininess", "builtin:wall?H=3", [], ["--buffers", "specular,shininess"]),
    ("zero ambient: the AO pass (gtao)", "builtin:colonnade", ["--ao", "gtao", "--ambient", "0"], ["--buffers", "AO,AO.raw"]),
    ("all rules together (--no-cull)", "builtin:colonnade", ["--ao", "gtao"], ["--no-cull"]),
]


def render(obscura, scene, flags, size, out):
    cmd = [obscura, "render", scene, "--size", size, "--quiet", "--out", out] + flags
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "stats.json")) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--obscura", default="build/bin/obscura")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--out", default="bench/culling-results.md")
    a = ap.parse_args()
    if not os.path.exists(a.obscura):
        sys.exit(f"culling_savings: {a.obscura} is not built (make build)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        obscura = os.path.join(tmp, "obscura")  # a copy, so a rebuild during the run changes nothing
        subprocess.run(["cp", a.obscura, obscura], check=True)
        for what, scene, flags, force in CASES:
            planned, forced = [], []
            for r in range(a.rounds):  # interleaved, so load changes hit both alike
                planned.append(render(obscura, scene, flags, a.size, os.path.join(tmp, "p")))
                forced.append(render(obscura, scene, flags + force, a.size, os.path.join(tmp, "f")))
            p_ms = statistics.median(s["render_ms"] for s in planned)
            f_ms = statistics.median(s["render_ms"] for s in forced)
            p, f = planned[-1], forced[-1]
            skipped = sum(x.get("tiles_skipped", 0) for x in p["passes"] if x["name"] == "shade")
            culled = ", ".join(c["name"] for c in p["culled_passes"]) or "none"
            rows.append((what, " ".join([scene] + flags), " ".join(force), p_ms, f_ms, p["frame_bytes"], f["frame_bytes"], culled, skipped))
            print(f"{what}: {p_ms:.1f} ms vs {f_ms:.1f} ms", file=sys.stderr)
    load = os.getloadavg()
    with open(a.out, "w") as f:
        f.write("# What the frame graph's rules save\n\n")
        f.write(f"`python3 bench/culling_savings.py --rounds {a.rounds} --size {a.size}` on {platform.node()}, "
                f"{os.cpu_count()} cores, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
                f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} at the end (the machine is shared: "
                "read the ratios, not the absolute times). Medians of interleaved runs; whole `render` time "
                "(frame graph execute), all threads.\n\n")
        f.write("| what the rule culls | frame | forced back with | planned ms | forced ms | time saved | planned bytes | forced bytes | bytes saved | passes culled in the plan | empty tiles skipped by shade |\n")
        f.write("|---|---|---|---:|---:|---:|---:|---:|---:|---|---:|\n")
        for what, frame, force, p_ms, f_ms, pb, fb, culled, skipped in rows:
            f.write(f"| {what} | `{frame}` | `{force}` | {p_ms:.1f} | {f_ms:.1f} | {100 * (1 - p_ms / f_ms):.0f}% | "
                    f"{pb / 2**20:.1f} MiB | {fb / 2**20:.1f} MiB | {100 * (1 - pb / fb):.0f}% | {culled} | {skipped} |\n")
    print(f"wrote {a.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
