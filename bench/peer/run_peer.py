#!/usr/bin/env python3
"""Obscura against glpeer (Mesa llvmpipe running the same deferred frame), interleaved, as ratios.

  python3 bench/peer/run_peer.py                      # the quick subset (see QUICK below), 3 rounds
  python3 bench/peer/run_peer.py --matrix full        # the whole matrix (hours on 2 cores)
  python3 bench/peer/run_peer.py table --raw FILE...  # rebuild the table from saved raw runs

What it does, for every configuration (size, scene, mode, K, L, threads):
  1. exports the peer's scene with its L lights (`glpeer ... --lights L --export-gltf X.glb`), once
     per (scene, L), so Obscura renders exactly the peer's triangles, materials, camera and lights;
  2. runs, round after round, A = glpeer (LP_NUM_THREADS=T) then B = `obscura render X.glb
     --threads T` (and C = the same with `--light-culling tiled` where Obscura has that flag):
     A B [C] A B [C] ..., so each ratio compares two runs made within seconds of each other;
  3. checks that both drew the same scene: Obscura's stats.json triangles and lights must equal
     the peer's GLPEER_PASS tris and L (a mismatch stops the run);
  4. writes bench/peer-results.md (between the markers below, so hand-written sections of the
     file survive): per-pass medians of both, the median over rounds of the per-round ratio
     peer / Obscura, its spread [min-max], the load average, the machine (lscpu), Mesa's version
     (GLPEER_INFO) and the command; then the one-shot frame against the warm one, with stats.json's
     render_ms and the process's wall time beside the pass sum (peer_tables.py says why).

Pass mapping: peer gbuffer = Obscura rasterize + gbuffer.*; peer ssao + blur = Obscura
ao.hemisphere (its depth-aware blur is inside that pass); peer lighting = Obscura shade (+ any
light-culling pass); total = the sum of every pass of the frame on both sides (glpeer's `total`).
Forward: peer `forward` = the sum of Obscura's passes with --pipeline forward.

Settings given to both: the same WxH, K (--k / --ao-samples, hemisphere AO), radius (the
peer's default for the scene, passed to both as --radius / --ao-radius), ambient 0.25 (the
peer's uAmbient; Obscura --ambient 0.25). Obscura gets the exported .glb; the peer draws its
built-in scene, which that file reproduces (glpeer README). The peer is found, in order: --glpeer
PATH (a built glpeer binary, or its source folder), the GLPEER environment variable (same), else
../shared/peer/glpeer next to the repository, which this script builds with cmake into a
temporary folder. If none is usable the script prints why and exits 0 (skipped): nothing in
Obscura's build or tests needs the peer. Python 3 standard library only.
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from peer_tables import cold_frame_lines, fmt, med, ratio_cell

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEFAULT_PEER_SRC = os.path.abspath(os.path.join(REPO, "..", "shared", "peer", "glpeer"))
DEFAULT_OUT = os.path.join(REPO, "bench", "peer-results.md")
BEGIN = "<!-- run_peer.py: generated table begins (do not edit by hand; rerun the script) -->"
END = "<!-- run_peer.py: generated table ends -->"

SCENES = {
    "spheres100k": ["--scene", "spheres", "--tris", "100000"],
    "spheres1M": ["--scene", "spheres", "--tris", "1000000"],
    "cornell": ["--scene", "cornell"],
}
# glpeer's default AO radius per scene (glpeer.cpp: 0.5 spheres, 0.25 cornell); passed to both.
RADIUS = {"spheres100k": 0.5, "spheres1M": 0.5, "cornell": 0.25}
AMBIENT = 0.25

# (size, scene, mode, K, L, threads)
def full_matrix():
    for th in (1, 2):
        for size in ("1280x720", "1920x1080"):
            for sc in SCENES:
                for k in (16, 64):
                    for l in (1, 16, 256):
                        yield (size, sc, "deferred", k, l, th)
                for l in (1, 16, 256):
                    yield (size, sc, "forward", 0, l, th)


# The smallest subset that still judges the performance targets, when the full matrix does not fit in the time
# available on the loaded machine: both sizes, spheres100k and cornell, K=16, L=16, deferred,
# 1 and 2 threads.
def quick_matrix():
    for th in (2, 1):
        for size in ("1280x720", "1920x1080"):
            for sc in ("spheres100k", "cornell"):
                yield (size, sc, "deferred", 16, 16, th)


# quick + the headline forward cell and a few cells that show K, L and triangle count scaling.
def extended_matrix():
    yield from quick_matrix()
    for th in (2, 1):
        yield ("1920x1080", "spheres100k", "forward", 0, 16, th)
    yield ("1920x1080", "spheres100k", "deferred", 64, 16, 2)
    yield ("1920x1080", "spheres100k", "deferred", 16, 1, 2)
    yield ("1920x1080", "spheres100k", "deferred", 16, 256, 2)
    yield ("1920x1080", "spheres1M", "deferred", 16, 16, 2)
    yield ("1280x720", "spheres100k", "forward", 0, 1, 2)
    yield ("1280x720", "spheres100k", "forward", 0, 256, 2)


MATRICES = {"quick": quick_matrix, "extended": extended_matrix, "full": full_matrix}


def log(msg):
    print(f"[run_peer {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return [float(x) for x in f.read().split()[:3]]
    except OSError:
        return [float("nan")] * 3


# ------------------------------------------------------------------ locating the programs ----
def build_peer(src):
    if not shutil.which("cmake"):
        return None, f"cmake is not installed, so the peer source at {src} cannot be built"
    build = os.path.join(tempfile.gettempdir(), "obscura-glpeer-build")
    log(f"building the peer from {src} into {build}")
    for cmd in (["cmake", "-S", src, "-B", build, "-DCMAKE_BUILD_TYPE=Release"],
                ["cmake", "--build", build, "-j2"]):
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            tail = "\n".join((r.stdout + r.stderr).strip().splitlines()[-15:])
            return None, (f"building the peer failed ({' '.join(cmd)}); it needs the Debian packages "
                          "cmake g++ libegl-dev libgl1-mesa-dev libegl-mesa0 libgl1-mesa-dri libstb-dev "
                          f"libtinygltf-dev nlohmann-json3-dev:\n{tail}")
    exe = os.path.join(build, "glpeer")
    return (exe, None) if os.access(exe, os.X_OK) else (None, f"no glpeer binary after building in {build}")


def find_peer(arg):
    cand = arg or os.environ.get("GLPEER")
    if cand:
        if os.path.isdir(cand) and os.path.exists(os.path.join(cand, "CMakeLists.txt")):
            return build_peer(cand)
        if os.path.isfile(cand) and os.access(cand, os.X_OK):
            return cand, None
        return None, f"--glpeer/GLPEER = {cand} is neither a glpeer binary nor its source folder"
    if os.path.exists(os.path.join(DEFAULT_PEER_SRC, "CMakeLists.txt")):
        return build_peer(DEFAULT_PEER_SRC)
    return None, f"no peer: pass --glpeer BIN, set GLPEER, or put its source at {DEFAULT_PEER_SRC}"


def find_obscura(arg):
    for c in ([arg] if arg else []) + [os.path.join(REPO, d, "bin", "obscura") for d in ("build-perf", "build-bench", "build")]:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def find_bench(arg, obscura):
    for c in ([arg] if arg else []) + [os.path.join(os.path.dirname(obscura), "obscura_bench")]:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            out = subprocess.run([c, "--benchmark_list_tests=true"], capture_output=True, text=True).stdout
            if "peer_frame.warm" in out:
                return c
    return None


def obscura_features(obscura):
    h = subprocess.run([obscura, "render", "--help"], capture_output=True, text=True).stdout
    return {"tiled": "--light-culling" in h and "tiled" in h, "forward": "--pipeline" in h and "forward" in h}


# ------------------------------------------------------------------ running ----
def parse_peer(stdout):
    info, passes, meta = {}, {}, {}
    for line in stdout.splitlines():
        if line.startswith("GLPEER_INFO"):
            info = kv(line)
        elif line.startswith("GLPEER_PASS"):
            d = kv(line)
            passes[d["pass"]] = float(d["median_ms"])
            meta = d
    return info, passes, meta


def kv(line):
    """key=value pairs, values possibly "quoted with spaces"."""
    out, i, s = {}, 0, line.split(" ", 1)[1] if " " in line else ""
    while i < len(s):
        while i < len(s) and s[i] == " ":
            i += 1
        j = s.find("=", i)
        if j < 0:
            break
        key = s[i:j]
        if j + 1 < len(s) and s[j + 1] == '"':
            e = s.find('"', j + 2)
            out[key], i = s[j + 2:e], e + 1
        else:
            e = s.find(" ", j + 1)
            e = len(s) if e < 0 else e
            out[key], i = s[j + 1:e], e
    return out


def run_peer(peer, cfg, a, work):
    size, sc, mode, k, l, th = cfg
    cmd = [peer] + SCENES[sc] + ["--mode", mode, "--lights", str(l), "--size", size, "--radius", str(RADIUS[sc]),
                                 "--frames", str(a.frames), "--warmup", "1", "--budget-s", str(a.budget_s),
                                 "--pipelined", "0"]
    if mode == "deferred":
        cmd += ["--k", str(k)]
    env = dict(os.environ, LP_NUM_THREADS=str(th))
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=a.timeout)
    if r.returncode != 0:
        raise RuntimeError(f"glpeer failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    info, passes, meta = parse_peer(r.stdout)
    return {"cmd": "LP_NUM_THREADS=%d %s" % (th, " ".join(cmd)), "info": info, "passes": passes,
            "tris": int(meta.get("tris", -1)), "L": int(meta.get("L", -1)), "radius": float(meta.get("radius", "nan"))}


def strip_non_position_bounds(path):
    """glpeer's export declares min/max -1..1 on the NORMAL accessor, which is not the normals'
    actual range; glTF 2.0 requires declared bounds to be exact, and Obscura's validator refuses
    the file (ACCESSOR_MIN_MISMATCH). min/max are optional except on POSITION, so drop them from
    every other accessor. The GLB is rewritten in place (JSON chunk re-padded with spaces)."""
    import struct
    with open(path, "rb") as f:
        data = f.read()
    magic, version, _ = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF":
        return
    jlen, jtype = struct.unpack_from("<II", data, 12)
    doc = json.loads(data[20:20 + jlen].decode("utf-8"))
    rest = data[20 + jlen:]
    positions = {p["attributes"]["POSITION"] for m in doc.get("meshes", []) for p in m["primitives"] if "POSITION" in p["attributes"]}
    for i, acc in enumerate(doc.get("accessors", [])):
        if i not in positions:
            acc.pop("min", None)
            acc.pop("max", None)
    j = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    j += b" " * ((4 - len(j) % 4) % 4)
    out = struct.pack("<4sII", b"glTF", version, 12 + 8 + len(j) + len(rest)) + struct.pack("<II", len(j), jtype) + j + rest
    with open(path, "wb") as f:
        f.write(out)


def compact_primitives(path):
    """glpeer's export gives every primitive (one per sphere) the WHOLE shared vertex accessor.
    Obscura's glTF loader copies a primitive's whole POSITION/NORMAL accessors into the scene, so
    it would hold (objects x vertices) vertices (101 x for spheres: ~5 M for 100k triangles) and
    transform and clip all of them every frame. That is a loader problem worth fixing (see
    peer-results.md), but the comparison is about rendering, so this rewrites the file with one
    POSITION/NORMAL accessor per primitive over just the vertices its indices use (the peer writes
    each object's vertices contiguously), indices rebased: the same triangles, normals,
    materials, camera and lights. Returns (vertices before, vertices after) as Obscura loads them."""
    import array
    import struct
    with open(path, "rb") as f:
        data = f.read()
    jlen = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + jlen].decode("utf-8"))
    bin_off = 20 + jlen + 8
    blen = struct.unpack_from("<I", data, 20 + jlen)[0]
    buf = bytearray(data[bin_off:bin_off + blen])
    accs, views = doc["accessors"], doc["bufferViews"]

    def acc_bytes(a, comp):
        v = views[a["bufferView"]]
        start = v.get("byteOffset", 0) + a.get("byteOffset", 0)
        return start, a["count"] * comp

    before = after = 0
    new_accs = list(accs)
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            ia = accs[prim["indices"]]
            if ia["componentType"] != 5125:  # only 32-bit indices (what glpeer writes)
                return None
            st, n = acc_bytes(ia, 4)
            idx = array.array("I", bytes(buf[st:st + n]))
            lo, hi = min(idx), max(idx)
            pa = accs[prim["attributes"]["POSITION"]]
            before += pa["count"]
            after += hi - lo + 1
            for i in range(len(idx)):
                idx[i] -= lo
            buf[st:st + n] = idx.tobytes()
            for attr in ("POSITION", "NORMAL"):
                if attr not in prim["attributes"]:
                    continue
                src = dict(accs[prim["attributes"][attr]])
                src["byteOffset"] = src.get("byteOffset", 0) + lo * 12
                src["count"] = hi - lo + 1
                src.pop("min", None)
                src.pop("max", None)
                views[src["bufferView"]]["byteStride"] = 12  # several accessors now share the view
                if attr == "POSITION":
                    ps, pn = acc_bytes(src, 12)
                    xyz = array.array("f", bytes(buf[ps:ps + pn]))
                    src["min"] = [min(xyz[k::3]) for k in range(3)]
                    src["max"] = [max(xyz[k::3]) for k in range(3)]
                new_accs.append(src)
                prim["attributes"][attr] = len(new_accs) - 1
    doc["accessors"] = new_accs
    # The original whole-buffer accessors stay (unused), which glTF allows.
    j = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    j += b" " * ((4 - len(j) % 4) % 4)
    out = (struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(j) + 8 + len(buf)) + struct.pack("<II", len(j), 0x4E4F534A) + j
           + struct.pack("<II", len(buf), 0x004E4942) + bytes(buf))
    with open(path, "wb") as f:
        f.write(out)
    return before, after


def export_scene(peer, sc, l, work, a):
    path = os.path.join(work, f"{sc}_L{l}{'_as_exported' if a.as_exported else ''}.glb")
    if not os.path.exists(path):
        cmd = [peer] + SCENES[sc] + ["--lights", str(l), "--export-gltf", path, "--size", "320x180", "--no-ao",
                                     "--frames", "1", "--warmup", "0", "--budget-s", "0.01", "--pipelined", "0"]
        r = subprocess.run(cmd, env=dict(os.environ, LP_NUM_THREADS="2"), capture_output=True, text=True, timeout=a.timeout)
        if r.returncode != 0 or not os.path.exists(path):
            raise RuntimeError(f"export failed: {' '.join(cmd)}\n{r.stderr[-2000:]}")
        strip_non_position_bounds(path)
        if not a.as_exported:
            counts = compact_primitives(path)
            if counts:
                log(f"{os.path.basename(path)}: one vertex range per primitive ({counts[0]} -> {counts[1]} vertices as Obscura loads them)")
    return path


def run_obscura(obscura, cfg, scene_file, variant, a, work):
    size, sc, mode, k, l, th = cfg
    out = os.path.join(work, "obscura_out")
    cmd = [obscura, "render", scene_file, "--size", size, "--threads", str(th), "--ambient", str(AMBIENT),
           "--quiet", "--out", out]
    if mode == "deferred":
        cmd += ["--ao", "hemisphere", "--ao-samples", str(k), "--ao-radius", str(RADIUS[sc])]
    else:
        cmd += ["--pipeline", "forward", "--ao", "none"]
    if variant == "tiled":
        cmd += ["--light-culling", "tiled"]
    stats_path = os.path.join(out, "stats.json")
    if os.path.exists(stats_path):
        os.remove(stats_path)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    if r.returncode != 0:
        raise RuntimeError(f"obscura failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    with open(stats_path) as f:
        st = json.load(f)
    raw = {p["name"]: float(p["ms"]) for p in st["passes"]}
    return {"cmd": " ".join(cmd), "raw_passes": raw, "passes": map_obscura(raw, mode), "tris": int(st["triangles"]),
            "L": int(st.get("lights", -1)), "render_ms": st.get("render_ms"),
            "wall_ms": (time.perf_counter() - t0) * 1e3}


def run_warm(bench, cfg, scene_file, a, culling="none"):
    """D (culling none) and E (tiled): the same frame rendered warm by obscura_bench's
    peer_frame.warm (bench_limits.cpp): one untimed frame, then --frames timed ones; per-pass
    medians of the graph's own timings, and each pass's counters (bytes, pixels, light evaluations)."""
    size, sc, mode, k, l, th = cfg
    env = dict(os.environ, OBSCURA_PEER_SCENE=scene_file, OBSCURA_PEER_SIZE=size, OBSCURA_PEER_AO_SAMPLES=str(max(k, 1)),
               OBSCURA_PEER_AO_RADIUS=str(RADIUS[sc]), OBSCURA_PEER_PIPELINE=mode, OBSCURA_PEER_CULLING=culling,
               OBSCURA_PEER_FRAMES=str(a.frames))
    cmd = [bench, f"--benchmark_filter=^peer_frame.warm/threads:{th}/", "--benchmark_format=json"]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=a.timeout)
    if r.returncode != 0:
        raise RuntimeError(f"obscura_bench failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr[-2000:]}")
    b = json.loads(r.stdout)["benchmarks"][0]
    if b.get("error_occurred"):
        raise RuntimeError(f"peer_frame.warm: {b.get('error_message')}")
    raw = {n[:-3]: float(v) for n, v in b.items() if n.endswith(".ms")}
    counters = {n: float(v) for n, v in b.items() if "#" in n}
    return {"cmd": " ".join(f"{k}={v}" for k, v in env.items() if k.startswith("OBSCURA_PEER")) + " " + " ".join(cmd),
            "raw_passes": raw, "passes": map_obscura(raw, mode), "tris": int(b["triangles"]), "L": int(b["lights"]),
            "counters": counters}


def measure_limits(bench, a):
    """This machine's write and copy bandwidth and AVX2 FMA peak, 1 and 2 threads (bench_limits.cpp):
    the best of a few repetitions, since on a shared machine noise only ever slows a kernel down."""
    cmd = [bench, "--benchmark_filter=^limits[.](write|copy|read|fma_avx2|first_touch)/", "--benchmark_repetitions=5",
           "--benchmark_min_time=0.1", "--benchmark_format=json"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    if r.returncode != 0:
        log(f"limits not measured ({' '.join(cmd)} failed): the fraction table stays empty")
        return {}
    best = {}
    for b in json.loads(r.stdout)["benchmarks"]:
        if b.get("run_type") != "iteration":
            continue
        name = b["name"].split("/")[0].split(".")[1]
        th = int(b["name"].split("threads:")[1].split("/")[0])
        v = b.get("GFLOP/s", b.get("bytes_per_second", 0.0) / 1e9)
        key = f"{name}/{th}"
        best[key] = max(best.get(key, 0.0), float(v))
    return best


def map_obscura(raw, mode):
    total = sum(raw.values())
    if mode == "forward":
        return {"forward": total, "total": total}
    g = sum(v for n, v in raw.items() if n == "rasterize" or n.startswith("gbuffer."))
    ao = sum(v for n, v in raw.items() if n.startswith("ao."))
    light = sum(v for n, v in raw.items() if n == "shade" or "light" in n)
    return {"gbuffer": g, "ssao+blur": ao, "lighting": light, "total": total}


def peer_mapped(p, mode):
    if mode == "forward":
        return {"forward": p.get("forward", p.get("total")), "total": p.get("total")}
    return {"gbuffer": p["gbuffer"], "ssao+blur": p["ssao"] + p["blur"], "lighting": p["lighting"], "total": p["total"],
            "ssao": p["ssao"], "blur": p["blur"]}


def run_matrix(a):
    peer, why = find_peer(a.glpeer)
    if not peer:
        print(f"run_peer.py: skipped: {why}")
        return 0
    obscura = find_obscura(a.obscura)
    if not obscura:
        print("run_peer.py: error: no obscura binary; build it (cmake --build build-perf --target obscura) or pass --obscura",
              file=sys.stderr)
        return 2
    feats = obscura_features(obscura)
    bench = find_bench(a.obscura_bench, obscura)
    if not bench:
        log("no obscura_bench with peer_frame.warm next to obscura: the warm column stays empty")
    cfgs = list(MATRICES[a.matrix]())
    if a.filter:
        cfgs = [c for c in cfgs if all(f in cfg_name(c) for f in a.filter)]
    if not feats["forward"]:
        skipped = [c for c in cfgs if c[2] == "forward"]
        cfgs = [c for c in cfgs if c[2] != "forward"]
        if skipped:
            log(f"obscura has no --pipeline forward: {len(skipped)} forward configurations left out")
    work = a.work or tempfile.mkdtemp(prefix="obscura-peer-")
    os.makedirs(work, exist_ok=True)
    raw_path = a.raw or os.path.join(work, "raw.jsonl")
    log(f"peer {peer}; obscura {obscura} (tiled culling: {feats['tiled']}, forward: {feats['forward']}); "
        f"{len(cfgs)} configurations x {a.rounds} rounds; raw runs -> {raw_path}")
    limits = measure_limits(bench, a) if bench else {}
    if limits:
        log("limits: " + ", ".join(f"{k} {v:.1f}" for k, v in sorted(limits.items())))
    header = {"kind": "header", "time": datetime.datetime.utcnow().isoformat(timespec="seconds") + "Z",
              "argv": sys.argv, "peer": peer, "obscura": obscura, "features": feats, "machine": machine(),
              "git": git_rev(), "load_start": loadavg(), "limits": limits, "warm_only": bool(a.warm_only)}
    with open(raw_path, "a") as raw:
        raw.write(json.dumps(header) + "\n")
        for n, cfg in enumerate(cfgs):
            size, sc, mode, k, l, th = cfg
            scene_file = export_scene(peer, sc, l, work, a)
            for rnd in range(a.rounds):
                rec = {"kind": "round", "cfg": list(cfg), "round": rnd, "load": loadavg()}
                rec["peer"] = run_peer(peer, cfg, a, work)
                if bench:
                    rec["obscura_warm"] = run_warm(bench, cfg, scene_file, a)
                    if feats["tiled"] and mode == "deferred":
                        rec["obscura_warm_tiled"] = run_warm(bench, cfg, scene_file, a, "tiled")
                if not a.warm_only or not bench:
                    rec["obscura"] = run_obscura(obscura, cfg, scene_file, "plain", a, work)
                    if feats["tiled"] and mode == "deferred":
                        rec["obscura_tiled"] = run_obscura(obscura, cfg, scene_file, "tiled", a, work)
                check_same(rec, cfg)
                raw.write(json.dumps(rec) + "\n")
                raw.flush()
                pm, om = peer_mapped(rec["peer"]["passes"], mode), (rec.get("obscura_warm") or rec["obscura"])["passes"]
                log(f"[{n + 1}/{len(cfgs)}] {size} {sc} {mode} K={k} L={l} T={th} round {rnd + 1}: "
                    f"peer {pm['total']:.1f} ms, obscura {'warm ' if 'obscura_warm' in rec else ''}{om['total']:.1f} ms, ratio {pm['total'] / om['total']:.2f} "
                    f"(load {rec['load'][0]:.1f})")
        raw.write(json.dumps({"kind": "footer", "load_end": loadavg(),
                              "time": datetime.datetime.utcnow().isoformat(timespec="seconds") + "Z"}) + "\n")
    write_results([raw_path], a.out)
    log(f"wrote {a.out}")
    return 0


def cfg_name(c):
    size, sc, mode, k, l, th = c
    return f"{size} {sc} {mode} K={k} L={l} T={th}"


def check_same(rec, cfg):
    p = rec["peer"]
    runs = [rec[k] for k in ("obscura", "obscura_tiled", "obscura_warm", "obscura_warm_tiled") if k in rec]
    o = runs[0]
    if any(r["tris"] != o["tris"] or r["L"] != o["L"] for r in runs):
        raise RuntimeError(f"Obscura's runs drew different scenes for {cfg}")
    if p["tris"] != o["tris"] or p["L"] != o["L"] or abs(p["radius"] - RADIUS[cfg[1]]) > 1e-6:
        raise RuntimeError(f"not the same scene for {cfg}: peer tris={p['tris']} L={p['L']} radius={p['radius']}, "
                           f"obscura tris={o['tris']} L={o['L']}")


def machine():
    m = {"python": platform.python_version(), "kernel": platform.release()}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            k, _, v = line.partition(":")
            if k.strip() in ("Model name", "CPU family", "Model", "CPU(s)", "Thread(s) per core", "L2 cache",
                             "L3 cache", "Hypervisor vendor"):
                m[k.strip()] = v.strip()
    except OSError:
        pass
    try:
        with open("/proc/meminfo") as f:
            m["MemTotal"] = f.readline().split(":")[1].strip()
        with open("/proc/cpuinfo") as f:
            flags = next((l.split(":", 1)[1].split() for l in f if l.startswith("flags")), [])
        m["isa"] = " ".join(x for x in ("avx2", "fma", "avx512f") if x in flags)
        m["virtual"] = "virtual machine (cpuid hypervisor flag)" if "hypervisor" in flags else "bare metal"
    except (OSError, IndexError):
        pass
    return m


def git_rev():
    r = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    d = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True)
    dirty = [l[3:] for l in d.stdout.splitlines() if l.strip()]
    return r.stdout.strip() + (f" + uncommitted changes to {', '.join(dirty)} (the tree is shared with other engineers)" if dirty else "")


# ------------------------------------------------------------------ the table ----
def write_results(raw_paths, out_path):
    headers, rounds, footers = [], [], []
    for p in raw_paths:
        with open(p) as f:
            for line in f:
                d = json.loads(line)
                (headers if d["kind"] == "header" else rounds if d["kind"] == "round" else footers).append(d)
    by = {}
    for r in rounds:
        by.setdefault(tuple(r["cfg"]), []).append(r)
    L = []
    w = L.append
    h0 = headers[0] if headers else {}
    mach = h0.get("machine", {})
    info = next((r["peer"]["info"] for r in rounds if r["peer"].get("info")), {})
    loads = [r["load"][0] for r in rounds]
    w(BEGIN)
    w("")
    for i, h in enumerate(headers):
        end = footers[i]["time"] if i < len(footers) else "?"
        argv = " ".join(os.path.basename(x) if k == 0 else x for k, x in enumerate(h.get("argv", [])))
        w(f"{'Runs' if i == 0 else '    '}: {h.get('time', '?')} to {end} UTC, Obscura commit {h.get('git', '?')}, `python3 {argv}`.")
    w("")
    w(f"- Machine: {mach.get('Model name', '?')} (family {mach.get('CPU family', '?')} model {mach.get('Model', '?')}), "
      f"{mach.get('CPU(s)', '?')} CPUs, {mach.get('Thread(s) per core', '?')} thread per core, {mach.get('isa', '?')}, "
      f"{mach.get('MemTotal', '?')} RAM, {mach.get('virtual', '?')}, Linux {mach.get('kernel', '?')} (lscpu; the guest "
      "reports no cache sizes).")
    w(f"- Peer: glpeer, `{info.get('renderer', '?')}`, GL `{info.get('version', '?')}`, EGL {info.get('egl', '?')} "
      f"{info.get('platform', '')}.")
    if loads:
        w(f"- Load average (1 min) when each round started: median {statistics.median(loads):.1f}, range "
          f"{min(loads):.1f}-{max(loads):.1f}, on {mach.get('CPU(s)', '?')} cores.")
    warm_only = all(h.get("warm_only") for h in headers) if headers else False
    w(f"- Rounds per configuration: {max(len(v) for v in by.values()) if by else 0}, each A = glpeer (its median over "
      "its timed frames, after 1 warm-up), then D = Obscura warm (obscura_bench `peer_frame.warm`: one untimed frame, "
      "then the median of the timed ones, as glpeer does)"
      + (", E = the same with `--light-culling tiled` (deferred only)" if h0.get("features", {}).get("tiled") else "")
      + ("" if warm_only else ", then B = a one-shot `obscura render` (cold: one process, so every buffer is allocated "
         "and first touched inside the frame; stats.json) and C = B with `--light-culling tiled`")
      + ". The warm columns are the fair comparison, and the targets below are judged on them."
      + (" This run was `--warm-only`: no cold columns." if warm_only else ""))
    w("- A cell is the median over rounds; **ratio** = median over rounds of (peer ms / Obscura ms) from the same "
      "round, [min-max] over rounds = the spread. Ratio > 1: Obscura is faster.")
    if not h0.get("features", {}).get("tiled"):
        w("- Tiled light culling column empty: the Obscura binary measured had no `--light-culling tiled` "
          "(`obscura render --help`).")
    w("")
    def peer_v(r, mode, ps):
        return peer_mapped(r["peer"]["passes"], mode)[ps]

    def column(rs, key, mode, ps):
        """Obscura ms of run `key` per round, and the per-round ratios peer / Obscura."""
        ms = [r[key]["passes"][ps] for r in rs if key in r]
        rat = [peer_v(r, mode, ps) / r[key]["passes"][ps] for r in rs if key in r and r[key]["passes"][ps] > 0]
        return ms, rat

    spread = lambda v: f"{max(v) / min(v):.2f}x" if len(v) > 1 and min(v) > 0 else "-"
    w("| threads | size | scene | tris | mode | K | L | pass | peer ms | Obscura warm ms | **ratio warm** | warm, tiled ms "
      "| ratio warm, tiled | cold ms | ratio cold | cold, tiled ms | ratio cold, tiled | peer spread | warm spread |")
    w("|---|---|---|---:|---|---:|---:|---|---:|---:|---|---:|---|---:|---|---:|---|---:|---:|")
    keys = sorted(by, key=lambda c: (-c[5], c[0], c[1], c[2], c[3], c[4]))
    PASSES = {"deferred": ["gbuffer", "ssao+blur", "lighting", "total"], "forward": ["forward"]}
    for cfg in keys:
        rs = by[cfg]
        size, sc, mode, k, l, th = cfg
        for ps in PASSES[mode]:
            pv = [peer_v(r, mode, ps) for r in rs]
            cells = []
            for key in ("obscura_warm", "obscura_warm_tiled", "obscura", "obscura_tiled"):
                ms, rat = column(rs, key, mode, ps)
                cells += [fmt(med(ms)) if ms else "", ratio_cell(rat) if ms else ""]
            wv = column(rs, "obscura_warm", mode, ps)[0]
            w(f"| {th} | {size} | {sc} | {rs[0]['peer']['tris']} | {mode} | {k or '-'} | {l} | {ps} | {fmt(med(pv))} | "
              + " | ".join(cells) + f" | {spread(pv)} | {spread(wv)} |")

    # Thread scaling where a configuration ran on both 1 and 2 threads.
    pairs = [(c, c[:5] + (2,)) for c in keys if c[5] == 1 and c[:5] + (2,) in by]
    if pairs:
        w("")
        w("Thread scaling: median 1-thread ms / median 2-thread ms (target for Obscura >= 1.85x on every pass).")
        w("")
        w("| size | scene | mode | K | L | pass | Obscura warm 1T/2T | Obscura cold 1T/2T | peer 1T/2T |")
        w("|---|---|---|---:|---:|---|---:|---:|---:|")
        for c1, c2 in pairs:
            mode = c1[2]
            for ps in PASSES[mode]:
                def ratio_of(key):
                    a1 = med([r[key]["passes"][ps] for r in by[c1] if key in r])
                    a2 = med([r[key]["passes"][ps] for r in by[c2] if key in r])
                    return f"{a1 / a2:.2f}x" if a1 and a2 else "-"
                p1 = med([peer_v(r, mode, ps) for r in by[c1]])
                p2 = med([peer_v(r, mode, ps) for r in by[c2]])
                w(f"| {c1[0]} | {c1[1]} | {mode} | {c1[3] or '-'} | {c1[4]} | {ps} | {ratio_of('obscura_warm')} | "
                  f"{ratio_of('obscura')} | {p1 / p2:.2f}x |")

    L += cold_frame_lines(by, keys)
    limits = next((h.get("limits") for h in headers if h.get("limits")), {})
    if limits:
        w("")
        w("The limits, measured by the same run before the first configuration (`obscura_bench "
          "--benchmark_filter='^limits[.](write|copy|read|fma_avx2|first_touch)/'`, best of 5; bench_limits.cpp): "
          + ", ".join(f"{k.replace('/', ' ')}T {v:.1f} {'GFLOP/s' if k.startswith('fma') else 'GB/s'}"
                      for k, v in sorted(limits.items())) + ".")
        w("")
        w("Fraction of the limit each warm pass reaches (no light culling). G-buffer: bytes the passes write (their "
          "`bytes_written` counters: visibility buffer + channels) / time / write bandwidth, the 40% target. "
          "SSAO: modelled flops (65 per tap + 390 per pixel for set-up and the blur) / time / AVX2 FMA peak. "
          "Shade: modelled flops (25 per shaded pixel + 80 per light evaluation, `pow` counted as 20) / time / peak. "
          "Flop models are estimates from the code; bytes are the passes' own counters.")
        w("")
        w("| threads | size | scene | K | L | G-buffer ms | written GB/s | of write BW | SSAO ms | GFLOP/s | of FMA peak "
          "| shade ms | GFLOP/s | of FMA peak |")
        w("|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for cfg in keys:
            size, sc, mode, k, l, th = cfg
            rs = [r for r in by[cfg] if "obscura_warm" in r and r["obscura_warm"].get("counters")]
            if mode != "deferred" or not rs:
                continue
            c = rs[-1]["obscura_warm"]["counters"]
            get = lambda pred, key: sum(v for n, v in c.items() if pred(n.split("#")[0]) and n.split("#")[1] == key)
            is_g = lambda n: n == "rasterize" or n.startswith("gbuffer.")
            is_ao = lambda n: n.startswith("ao.")
            is_sh = lambda n: n == "shade"
            g_ms = med([r["obscura_warm"]["passes"]["gbuffer"] for r in rs])
            a_ms = med([r["obscura_warm"]["passes"]["ssao+blur"] for r in rs])
            s_ms = med([r["obscura_warm"]["raw_passes"].get("shade", 0.0) for r in rs])
            wbw, peak = limits.get(f"write/{th}"), limits.get(f"fma_avx2/{th}")
            g_gbs = get(is_g, "bytes_written") / (g_ms * 1e-3) / 1e9 if g_ms else None
            a_fl = get(is_ao, "pixels") * (65 * get(is_ao, "samples_per_pixel") + 390)
            s_fl = 25 * get(is_sh, "pixels_shaded") + 80 * get(is_sh, "light_evaluations")
            a_gf = a_fl / (a_ms * 1e-3) / 1e9 if a_ms else None
            s_gf = s_fl / (s_ms * 1e-3) / 1e9 if s_ms else None
            pct = lambda x, lim: f"**{100 * x / lim:.0f}%**" if x is not None and lim else "-"
            w(f"| {th} | {size} | {sc} | {k} | {l} | {fmt(g_ms)} | {fmt(g_gbs)} | {pct(g_gbs, wbw)} | {fmt(a_ms)} | "
              f"{fmt(a_gf)} | {pct(a_gf, peak)} | {fmt(s_ms)} | {fmt(s_gf)} | {pct(s_gf, peak)} |")

    # The performance targets, judged on the warm column (both renderers timed after a warm-up frame).
    def warm_ratios(pred, ps):
        out = []
        for cfg in keys:
            if pred(cfg):
                out += [(cfg, x) for x in [med(column(by[cfg], "obscura_warm", cfg[2], ps)[1])] if x is not None]
        return out
    checks = []
    head = ("1920x1080", "spheres100k", "deferred", 16, 16, 2)
    if head in by:
        x = med(column(by[head], "obscura_warm", "deferred", "total")[1])
        checks.append(("whole deferred frame, 1080p, spheres100k, K=16, L=16, 2 threads >= 4x", f"{x:.2f}x", x >= 4))
    def summary(rr, goal):
        lo = min(rr, key=lambda t: t[1])
        hi = max(rr, key=lambda t: t[1])
        met = sum(1 for _, x in rr if x >= goal)
        misses = sorted((t for t in rr if t[1] < goal), key=lambda t: t[1])
        text = f"{met} of {len(rr)} configurations; worst {lo[1]:.2f}x ({cfg_name(lo[0])}), best {hi[1]:.2f}x ({cfg_name(hi[0])})"
        if misses and len(misses) <= 6:
            text += "; below: " + ", ".join(f"{cfg_name(c)} {x:.2f}x" for c, x in misses)
        return text, lo[1] >= goal
    for ps in ("gbuffer", "ssao+blur", "lighting"):
        rr = warm_ratios(lambda c: c[2] == "deferred", ps)
        if rr:
            checks.append((f"{ps} >= 3x in every configuration", *summary(rr, 3.0)))
    rr = warm_ratios(lambda c: c[2] == "forward" and c[4] == 16, "forward")
    if rr:
        checks.append(("forward, 16 lights >= 3x", *summary(rr, 3.0)))
    scal = []
    for c1, c2 in pairs:
        for ps in PASSES[c1[2]]:
            a1 = med([r["obscura_warm"]["passes"][ps] for r in by[c1] if "obscura_warm" in r])
            a2 = med([r["obscura_warm"]["passes"][ps] for r in by[c2] if "obscura_warm" in r])
            if a1 and a2:
                scal.append((c1, ps, a1 / a2))
    if scal:
        lo = min(scal, key=lambda t: t[2])
        met = sum(1 for t in scal if t[2] >= 1.85)
        checks.append(("2 threads >= 1.85x 1 thread on every pass", f"{met} of {len(scal)} (configuration, pass) pairs; worst "
                       f"{lo[2]:.2f}x ({lo[1]}, {cfg_name(lo[0])[:-4]}), median {statistics.median(t[2] for t in scal):.2f}x",
                       lo[2] >= 1.85))
    g_fracs = []
    for cfg in keys:
        rs = [r for r in by[cfg] if "obscura_warm" in r and r["obscura_warm"].get("counters")]
        if cfg[2] != "deferred" or not rs or not limits.get(f"write/{cfg[5]}") or cfg[1] == "cornell":
            continue
        c = rs[-1]["obscura_warm"]["counters"]
        wb = sum(v for n, v in c.items() if (n.split("#")[0] == "rasterize" or n.startswith("gbuffer.")) and n.endswith("#bytes_written"))
        g_ms = med([r["obscura_warm"]["passes"]["gbuffer"] for r in rs])
        if g_ms:
            g_fracs.append((cfg, wb / (g_ms * 1e-3) / 1e9 / limits[f"write/{cfg[5]}"]))
    if g_fracs:
        lo = min(g_fracs, key=lambda t: t[1])
        hi = max(g_fracs, key=lambda t: t[1])
        checks.append(("G-buffer pass writes >= 40% of the write bandwidth (spheres)",
                       f"{100 * lo[1]:.0f}% ({cfg_name(lo[0])}) to {100 * hi[1]:.0f}% ({cfg_name(hi[0])})", lo[1] >= 0.4))
    if checks:
        w("")
        w("The performance targets, judged by this run's warm column:")
        w("")
        w("| target | this run | met? |")
        w("|---|---|---|")
        for name, val, ok in checks:
            w(f"| {name} | {val} | {'yes' if ok else '**no**'} |")
    w("")
    w("Obscura's own passes (median ms over rounds, the graph's pass names) for each configuration:")
    w("")
    for cfg in keys:
        key = "obscura_warm" if all("obscura_warm" in r for r in by[cfg]) else "obscura"
        names = sorted({n for r in by[cfg] for n in r[key]["raw_passes"]})
        cells = ", ".join(f"{n} {med([r[key]['raw_passes'].get(n) for r in by[cfg]]):.1f}" for n in names)
        w(f"- T={cfg[5]} {cfg[0]} {cfg[1]} {cfg[2]} K={cfg[3]} L={cfg[4]} ({'warm' if key == 'obscura_warm' else 'cold'}): {cells}")
    w("")
    ex = next(iter(by.values()))[0] if by else None
    if ex:
        w("Example commands (one round of the first configuration):")
        w("")
        w("```sh")
        w(ex["peer"]["cmd"].replace(h0.get("peer", "\0"), "glpeer"))
        for key in ("obscura", "obscura_warm"):
            if key in ex:
                w(ex[key]["cmd"].replace(h0.get("obscura", "\0"), "obscura"))
        w("```")
    w("")
    w(END)
    text = "\n".join(L) + "\n"
    if os.path.exists(out_path):
        old = open(out_path).read()
        if BEGIN in old and END in old:
            text = old[:old.index(BEGIN)] + text + old[old.index(END) + len(END) + 1:]
        else:
            text = old.rstrip("\n") + "\n\n" + text
    else:
        text = "# Obscura against llvmpipe (glpeer)\n\n" + text
    with open(out_path, "w") as f:
        f.write(text)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", nargs="?", default="run", choices=["run", "table"])
    ap.add_argument("--glpeer", help="glpeer binary or source folder (default: $GLPEER, else ../shared/peer/glpeer)")
    ap.add_argument("--obscura", help="obscura binary (default: build-perf/, build-bench/ or build/ bin/obscura)")
    ap.add_argument("--obscura-bench", help="obscura_bench with peer_frame.warm (default: next to obscura)")
    ap.add_argument("--matrix", choices=sorted(MATRICES), default="quick",
                    help="quick: the documented subset; extended: + forward and K/L/1M cells; full: the whole matrix")
    ap.add_argument("--filter", nargs="*", help="run only configurations whose name ('1920x1080 spheres100k deferred "
                    "K=16 L=16 T=2') contains every one of these strings")
    ap.add_argument("--rounds", type=int, default=3, help="A B rounds per configuration (default 3)")
    ap.add_argument("--frames", type=int, default=5, help="glpeer timed frames per run (default 5)")
    ap.add_argument("--budget-s", type=float, default=2.0, help="glpeer --budget-s (default 2: at least 3 frames)")
    ap.add_argument("--as-exported", action="store_true",
                    help="give Obscura glpeer's file as written (every primitive carries the whole vertex buffer) "
                         "instead of one vertex range per primitive")
    ap.add_argument("--warm-only", action="store_true",
                    help="time Obscura warm only (D, and E with tiled culling), leaving out the one-shot cold runs B and C "
                         "(the full matrix fits in an hour this way)")
    ap.add_argument("--timeout", type=float, default=900, help="seconds per process")
    ap.add_argument("--work", help="folder for exported scenes and outputs (default: a new temporary folder)")
    ap.add_argument("--raw", nargs="*", help="run: JSON-lines file to append every round to; table: files to read")
    ap.add_argument("--out", default=DEFAULT_OUT, help="markdown file to write (default bench/peer-results.md)")
    a = ap.parse_args()
    if a.action == "table":
        if not a.raw:
            ap.error("table needs --raw FILE...")
        write_results(a.raw, a.out)
        return 0
    a.raw = a.raw[0] if a.raw else None
    return run_matrix(a)


if __name__ == "__main__":
    sys.exit(main())
