"""The obscura module against the command line: the same buffers bit for bit, the same files,
the same messages; memory that outlives the Frame; renders from two threads at once."""
import gc
import json
import math
import os
import re
import sys
import threading
import weakref

import numpy as np
import pytest

import obscura
from conftest import read_exr, run_cli

# (keyword arguments of render, the same as command-line flags); small sizes, several pipelines.
CASES = [
    ("builtin:cornell", dict(size=(64, 48), ao="gtao", buffers=["all"])),
    ("builtin:colonnade", dict(size=(80, 45), pipeline="forward-zprepass", ao="hbao", lights=12, light_culling="tiled",
                               buffers=["all"])),
    ("builtin:cornell", dict(size=(40, 30), ao="raytraced", ao_samples=8, ssaa=2, buffers=["all"])),
    ("builtin:spheres", dict(size=(48, 32), ao="ssdo", ao_radius=0.3, buffers=["all"])),
    ("builtin:cornell", dict(size=(40, 30), pipeline="forward", lights=4, buffers=["Z", "N", "id", "overdraw"])),
    ("builtin:cornell", dict(size=(64, 48), ao="hemisphere", gbuffer_format="compact", buffers=["all"])),
    ("builtin:spheres", dict(size=(48, 32), ao="ssdo", gbuffer_format="compact", buffers=["all"])),
]


def flags(kw):
    """The command-line flags for render()'s keyword arguments (the same names)."""
    out = []
    for k, v in kw.items():
        flag = "--" + k.replace("_", "-")
        if k == "size":
            out += [flag, f"{v[0]}x{v[1]}"]
        elif k == "buffers":
            out += [flag, ",".join(v)]
        else:
            out += [flag, str(v)]
    return out


@pytest.mark.parametrize("scene,kw", CASES)
def test_every_array_is_bit_equal_to_the_command_lines_buffers_exr(cli, tmp_path, scene, kw):
    frame = obscura.render(obscura.load_scene(scene), **kw)
    cli("render", scene, *flags(kw), "--quiet", "--out", str(tmp_path))
    exr = read_exr(str(tmp_path / "buffers.exr"))
    assert sorted(frame.buffers) == sorted(exr)  # the same channels, none missing, none extra
    for name, plane in frame.buffers.items():
        assert plane.dtype == exr[name].dtype, name
        assert plane.shape == exr[name].shape, name
        assert plane.tobytes() == exr[name].tobytes(), name
    beauty = read_exr(str(tmp_path / "beauty.exr"))
    assert frame.beauty.tobytes() == np.stack([beauty[c] for c in "RGB"], axis=-1).tobytes()


def test_arrays_are_typed_read_only_views_of_the_frame():
    frame = obscura.render(obscura.load_scene("builtin:cornell"), size=(32, 24), buffers=["all"])
    z, ids = frame.buffers["Z"], frame.buffers["id"]
    assert z.dtype == np.float32 and ids.dtype == np.uint32 and z.shape == (24, 32)
    with pytest.raises(ValueError):
        z[0, 0] = 1.0
    assert np.shares_memory(frame.buffers["Z"], z)  # a view of the frame's plane, not a copy
    n = frame.buffer("N")
    assert n.shape == (24, 32, 3)
    for k, axis in enumerate("XYZ"):
        assert np.array_equal(n[..., k], frame.buffers["N." + axis])
    assert frame.buffer("Z").shape == (24, 32)
    with pytest.raises(ValueError):
        frame.buffer("no-such-buffer")


def test_arrays_stay_valid_after_the_frame_is_dropped():
    frame = obscura.render(obscura.load_scene("builtin:cornell"), size=(48, 32), buffers=["Z", "N"])
    z = frame.buffers["Z"]
    expected = z.copy()
    alive = weakref.ref(frame)
    del frame
    gc.collect()
    assert alive() is not None  # the array holds the frame
    junk = [np.full((48, 32), 7.0, np.float32) for _ in range(64)]  # reuse freed memory, if any were freed
    assert np.array_equal(z, expected)
    del z, junk
    gc.collect()
    assert alive() is None  # and lets it go with the last array


def test_a_missing_buffer_is_refused_naming_how_to_ask_for_it():
    frame = obscura.render(obscura.load_scene("builtin:cornell"), size=(16, 16), buffers=["Z"])
    with pytest.raises(KeyError, match="buffers=\\['AO'\\]"):
        frame.buffer("AO")
    forward = obscura.render(obscura.load_scene("builtin:cornell"), size=(16, 16), pipeline="forward")
    assert forward.buffers == {}  # a single forward pass keeps no G-buffer
    with pytest.raises(KeyError, match="buffers=\\['Z'\\]"):
        forward.covered


def test_bad_input_raises_obscura_error_with_the_command_lines_message(cli, tmp_path):
    bad = tmp_path / "broken.gltf"
    bad.write_text('{"asset": {"version": "2.0"}, "meshes": [')
    for spec in [str(bad), str(tmp_path / "missing.gltf"), "builtin:no-such-scene"]:
        with pytest.raises(obscura.Error) as e:
            obscura.load_scene(spec)
        p = cli("render", spec, "--quiet", "--out", str(tmp_path / "out"), check=False)
        assert p.returncode == 2
        assert p.stderr.strip() == "obscura: error: " + str(e.value)
        if not spec.startswith("builtin:"):
            assert spec in str(e.value)


@pytest.mark.parametrize("kw,flag_args", [
    (dict(ao_samples=0), ["--ao-samples", "0"]),
    (dict(size=(0, 10)), ["--size", "0x10"]),
    (dict(pipeline="sideways"), ["--pipeline", "sideways"]),
    (dict(gbuffer_format="half"), ["--gbuffer-format", "half"]),
    (dict(gbuffer_format="compact", pipeline="forward"), ["--gbuffer-format", "compact", "--pipeline", "forward"]),
])
def test_bad_options_raise_value_error_with_the_flags_message(cli, tmp_path, kw, flag_args):
    scene = obscura.load_scene("builtin:cornell")
    with pytest.raises(ValueError) as e:
        obscura.render(scene, **kw)
    p = cli("render", "builtin:cornell", *flag_args, "--quiet", "--out", str(tmp_path), check=False)
    assert p.returncode == 1
    assert p.stderr.strip() == "obscura: error: " + str(e.value)


# (keyword, its key in option_ranges(), the keywords it needs to apply)
RANGE_CASES = [
    ("ao_samples", "ao_samples", dict(ao="gtao")),
    ("ao_samples", "ao_samples (raytraced)", dict(ao="raytraced")),
    ("ao_hybrid_rays", "ao_hybrid_rays", dict(ao="hybrid")),
    ("ao_max_samples", "ao_max_samples", dict(ao="raytraced", ao_target_error=0.01)),
    ("ao_layers", "ao_layers", dict(ao="gtao")),
    ("ao_guard_band", "ao_guard_band", dict(ao="gtao")),
    ("lights", "lights", dict()),
    ("ssaa", "ssaa", dict()),
]


@pytest.mark.parametrize("kw,key,companions", RANGE_CASES)
def test_each_options_ends_are_accepted_and_one_past_is_refused_as_the_command_line_does(cli, tmp_path, kw, key, companions):
    lo, hi = obscura.option_ranges()[key]
    scene = obscura.load_scene("builtin:cornell")
    for v in (lo, hi):
        frame = obscura.render(scene, size=(4, 4), ambient=0.5, **companions, **{kw: v})
        if kw == "ao_samples":
            assert frame.stats["ao"]["samples"] == v
        if kw == "ssaa":
            assert frame.stats["ssaa"] == v
    for v in (lo - 1, hi + 1):
        with pytest.raises(ValueError) as e:
            obscura.render(scene, size=(4, 4), **companions, **{kw: v})
        assert f"expected a whole number from {lo} to {hi}" in str(e.value)
        p = cli("render", "builtin:cornell", *flags(dict(companions, **{kw: v})), "--quiet", "--out", str(tmp_path), check=False)
        assert p.returncode == 1
        assert p.stderr.strip() == "obscura: error: " + str(e.value)


@pytest.mark.parametrize("kw,companions", [
    ("ao_radius", dict(ao="gtao")),
    ("ao_thickness", dict(ao="gtao")),
    ("ao_layer_separation", dict(ao="gtao", ao_layers=2)),
    ("ao_target_error", dict(ao="raytraced")),
])
def test_lengths_and_the_target_error_are_positive_finite_as_on_the_command_line(cli, tmp_path, kw, companions):
    scene = obscura.load_scene("builtin:cornell")
    obscura.render(scene, size=(4, 4), ambient=0.5, **companions, **{kw: 1e-6})
    flag = "--" + kw.replace("_", "-")
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError) as e:
            obscura.render(scene, size=(4, 4), **companions, **{kw: bad})
        assert str(e.value).startswith(flag + ": expected a positive number ("), str(e.value)
        p = cli("render", "builtin:cornell", *flags(companions), flag, str(bad), "--quiet", "--out", str(tmp_path), check=False)
        assert p.returncode == 1
        assert p.stderr.startswith("obscura: error: " + flag + ": expected a positive number ("), p.stderr


def test_wrong_types_raise_type_error():
    scene = obscura.load_scene("builtin:cornell")
    for kw in [dict(lights="many"), dict(size=(1.5, 2)), dict(size=3), dict(buffers="Z")]:
        with pytest.raises(TypeError):
            obscura.render(scene, **kw)
    with pytest.raises(TypeError):
        obscura.render("builtin:cornell")


def test_a_bad_camera_index_raises_obscura_error():
    with pytest.raises(obscura.Error, match="camera"):
        obscura.render(obscura.load_scene("builtin:cornell"), size=(8, 8), camera=5)


def test_every_render_flag_is_a_keyword_documented_with_its_default():
    help_text = run_cli("render", "--help").stdout
    cli_only = {"out", "inspect", "quiet", "pixel", "help", "dot"}  # files and printing: Frame.write/.pixel
    loading = {"allow_external_uris"}  # what a scene may read: a keyword of load_scene
    flags = {m.replace("-", "_") for m in re.findall(r"^  --([a-z-]+)", help_text, re.M)} - cli_only - loading
    load_doc = obscura.load_scene.__doc__
    for name in loading:
        assert re.search(rf"\b{name}\b[^,]*=", load_doc.split("->")[0]), f"load_scene() has no keyword {name}"
        assert "default" in load_doc.split(name)[-1].lower(), f"{name}: no default documented"
    doc = obscura.render.__doc__
    signature = doc.split("->")[0]
    # The option table: "  name   text" and its continuation lines, indented deeper.
    blocks = dict(re.findall(r"^  ([a-z_]+) +(.*?)(?=^  [a-z_]+ |^\S|\Z)", doc, re.M | re.S))
    for name in flags:
        assert re.search(rf"\b{name}\b[^,]*=", signature), f"render() has no keyword {name}"
        assert name in blocks, f"{name} is not documented"
        assert "default" in blocks[name].lower(), f"{name}: no default documented"


def test_write_makes_the_command_lines_files(cli, tmp_path):
    kw = dict(size=(48, 32), ao="gtao", buffers=["all"])
    frame = obscura.render(obscura.load_scene("builtin:cornell"), **kw)
    frame.write(str(tmp_path / "py"), inspect=True)
    cli("render", "builtin:cornell", *flags(kw), "--inspect", "--quiet", "--out", str(tmp_path / "cli"))
    py_files = sorted(os.listdir(tmp_path / "py"))
    assert py_files == sorted(os.listdir(tmp_path / "cli"))
    for exr in ["buffers.exr", "beauty.exr"]:
        a, b = read_exr(str(tmp_path / "py" / exr)), read_exr(str(tmp_path / "cli" / exr))
        assert {k: v.tobytes() for k, v in a.items()} == {k: v.tobytes() for k, v in b.items()}
    for png in [f for f in py_files if f.endswith(".png")]:
        assert (tmp_path / "py" / png).read_bytes() == (tmp_path / "cli" / png).read_bytes(), png
    ours, theirs = (json.loads((tmp_path / d / "stats.json").read_text()) for d in ("py", "cli"))
    assert ours == frame.stats

    def untimed(j):
        j = dict(j, render_ms=0, threads=0)
        j["passes"] = [{k: v for k, v in p.items() if k != "ms"} for p in j["passes"]]
        return j
    assert untimed(ours) == untimed(theirs)


def test_stats_plan_and_pixel_are_the_command_lines(cli, tmp_path):
    scene = obscura.load_scene("builtin:cornell")
    frame = obscura.render(scene, size=(64, 48), ao="gtao")
    assert frame.stats["width"] == 64 and frame.stats["ao"]["method"] == "gtao"
    # The default radius is 5% of the bounding-sphere radius: the Cornell box is a 2-unit cube, R = sqrt(3).
    assert frame.stats["ao_radius"] == pytest.approx(0.05 * math.sqrt(3), rel=1e-6)
    assert frame.stats["ao_radius_source"] == "default (5%% of the bounding-sphere radius %.4g)" % math.sqrt(3)
    assert obscura.render(scene, size=(64, 48), ao="gtao", ao_radius=0.25).stats["ao_radius_source"] == "flag"
    assert frame.plan()["text"] == cli("plan", "builtin:cornell", "--size", "64x48", "--ao", "gtao").stdout
    assert any(p["name"] == "ao.gtao" and p["live"] for p in frame.plan()["passes"])
    px = frame.pixel(32, 24)
    out = cli("render", "builtin:cornell", "--size", "64x48", "--ao", "gtao", "--pixel", "32,24", "--quiet",
              "--out", str(tmp_path)).stdout
    assert px["text"] == out
    assert px["beauty"] == tuple(float(frame.beauty[24, 32, k]) for k in range(3))
    assert px["buffers"]["Z"] == float(frame.buffers["Z"][24, 32])
    assert [s["pass"] for s in px["sections"]][0] == "rasterize"
    with pytest.raises(ValueError, match="outside"):
        frame.pixel(64, 0)


def test_the_guard_band_is_ignored_by_hybrid_as_on_the_command_line(cli):
    """ao_guard_band is for the screen-space methods: hybrid renders without a band (its rays see
    off screen), its plan says so in the command line's words, and gtao draws the band."""
    scene = obscura.load_scene("builtin:cornell")
    kw = dict(size=(64, 48), ao_samples=4, ao_guard_band=16)
    hybrid = obscura.render(scene, ao="hybrid", ao_hybrid_rays=4, buffers=["AO"], **kw)
    plain = obscura.render(scene, ao="hybrid", ao_hybrid_rays=4, buffers=["AO"], **dict(kw, ao_guard_band=0))
    gtao = obscura.render(scene, ao="gtao", **kw)
    assert hybrid.stats["ao"]["guard_band"] == 0 and gtao.stats["ao"]["guard_band"] == 16
    assert np.array_equal(hybrid.buffers["AO"], plain.buffers["AO"])
    text = hybrid.plan()["text"]
    assert "guard band ignored (hybrid traces rays at every pixel whose gtao taps leave the screen)" in text
    graph = text.split("\nRules:")[0]  # the rules name the pass too
    assert "rasterize.band" not in graph and "rasterize.band" in gtao.plan()["text"].split("\nRules:")[0]
    assert text == cli("plan", "builtin:cornell", "--size", "64x48", "--ao", "hybrid", "--ao-samples", "4",
                       "--ao-hybrid-rays", "4", "--ao-guard-band", "16", "--buffers", "AO").stdout


def test_scene_counts_and_bounds():
    s = obscura.load_scene("builtin:cornell")
    assert s.triangles > 0 and s.materials > 0 and s.lights >= 0 and s.cameras >= 0
    lo, hi = s.bounds
    assert all(a <= b for a, b in zip(lo, hi))


def test_renders_from_two_python_threads_at_once_match_sequential_renders():
    scene = obscura.load_scene("builtin:colonnade")
    settings = [dict(size=(96, 54), ao="gtao", buffers=["AO", "N"], threads=1),
                dict(size=(64, 40), ao="hemisphere", lights=8, light_culling="clustered", buffers=["AO"], threads=2)]
    expected = [obscura.render(scene, **kw).buffers for kw in settings]
    results = [None, None]
    errors = []
    start = threading.Barrier(2)

    def work(i):
        try:
            start.wait()
            for _ in range(3):
                results[i] = obscura.render(scene, **settings[i]).buffers
        except Exception as e:  # pragma: no cover - reported below
            errors.append(e)
    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for got, want in zip(results, expected):
        assert sorted(got) == sorted(want)
        for k in want:
            assert got[k].tobytes() == want[k].tobytes(), k


def test_the_gil_is_released_while_a_frame_renders():
    # With a switch interval of 100 s Python never takes the GIL from a running thread: thread B
    # (waiting for A to start rendering) can run only while A has let the GIL go, which A does
    # nowhere in this loop but inside render(). Without the release, b_ran stays False.
    scene = obscura.load_scene("builtin:cornell")
    entering, state = threading.Event(), {"b_ran": False, "a_saw": False}

    def a():
        entering.set()
        for _ in range(50):
            obscura.render(scene, size=(64, 48), ao="raytraced", ao_samples=16, threads=1)
            if state["b_ran"]:
                break
        state["a_saw"] = state["b_ran"]

    def b():
        entering.wait()
        state["b_ran"] = True

    old = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    try:
        threads = [threading.Thread(target=a), threading.Thread(target=b)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(old)
    assert state["a_saw"]


def test_a_missing_module_is_a_skip_here_and_a_failure_under_require(tmp_path):
    """conftest's rule, run on a throwaway suite whose OpenImageIO import fails (a stand-in module
    that raises ImportError, first on the path): a skip that says why without
    OBSCURA_REQUIRE_PYTHON, a failure naming the module with it; any other skip fails under it too."""
    blocker = tmp_path / "blocked"
    blocker.mkdir()
    (blocker / "OpenImageIO.py").write_text("raise ImportError('simulated: not installed')\n")
    suite = tmp_path / "suite"
    suite.mkdir()
    here = os.path.dirname(os.path.abspath(__file__))
    (suite / "conftest.py").write_text(open(os.path.join(here, "conftest.py")).read())
    (suite / "test_needs_oiio.py").write_text(
        "from conftest import read_exr\n\n"
        "def test_reads():\n    read_exr('x.exr')\n\n"
        "def test_other_skip():\n    import pytest\n    pytest.skip('not here')\n")
    import subprocess
    results = {}
    for require in ("", "1"):
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(blocker), os.environ.get("PYTHONPATH", "")]),
                   OBSCURA_REQUIRE_PYTHON=require)
        p = subprocess.run([sys.executable, "-m", "pytest", "-q", "-rA", "-p", "no:cacheprovider", str(suite)],
                           capture_output=True, text=True, env=env, cwd=str(suite))
        results[require] = (p.returncode, p.stdout + p.stderr)
    code, out = results[""]
    assert code == 0, out
    assert "2 skipped" in out and "OpenImageIO is missing" in out, out
    code, out = results["1"]
    assert code != 0, out
    assert "2 failed" in out, out
    assert "OBSCURA_REQUIRE_PYTHON is set, so this is a failure" in out and "not here" in out, out


# The option table (obscura.render_options(), apps/cli/render_options.cpp) against what it makes:
# each keyword is a flag the command line takes, with the same default and the same refusals, and
# each option is in `render --help`, help(obscura.render) and README.md's list.
OPTIONS = obscura.render_options()
KEYWORD_OPTIONS = [o for o in OPTIONS if o["keyword"]]


def keywords_of(needs):
    """An option's `needs` flags (["--ao", "gtao", ...]) as render()'s keywords."""
    by_flag = {o["flag"]: o for o in OPTIONS}
    out = {}
    for flag, text in zip(needs[::2], needs[1::2]):
        o = by_flag[flag]
        if o["range"]:
            out[o["keyword"]] = int(text)
        elif re.fullmatch(r"[0-9.]+", text):
            out[o["keyword"]] = float(text)
        else:
            out[o["keyword"]] = text
    return out


def readme_option_list():
    with open(os.path.join(os.environ.get("OBSCURA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")), "README.md")) as f:
        readme = f.read()
    begin = readme.index("<!-- render options:")
    return readme[begin:readme.index("<!-- end of render options -->")]


def test_every_option_is_in_help_the_docstring_and_readme():
    help_text = run_cli("render", "--help").stdout
    readme = readme_option_list()
    doc = obscura.render.__doc__
    signature = doc.split("->")[0]
    blocks = dict(re.findall(r"^  ([a-z_]+) +(.*?)(?=^  [a-z_]+ |^\S|\Z)", doc, re.M | re.S))
    for o in OPTIONS:
        assert re.search(rf"^  {re.escape(o['flag'])}\b", help_text, re.M), f"--help lacks {o['flag']}"
        assert f"| `{o['flag']}" in readme, f"README.md's option list lacks {o['flag']}"
        if not o["keyword"]:
            continue
        assert f"{o['keyword']}={o['default']!r}" in signature, o["keyword"]
        block = " ".join(blocks[o["keyword"]].split())
        assert f"Default {o['default']!r}" in block, block
        assert f"Flag {o['flag']}." in block, block
        if o["range"]:
            assert f"{o['range'][0]}..{o['range'][1]}" in block, block


@pytest.mark.parametrize("option", [o for o in KEYWORD_OPTIONS if o["default"] not in (None, False)], ids=lambda o: o["keyword"])
def test_each_keywords_default_is_its_flags_default(cli, option):
    """Giving the default changes nothing, in Python and on the command line (whose plan, printed
    without rendering, states every setting)."""
    scene = obscura.load_scene("builtin:cornell")
    kw = keywords_of(option["needs"])
    small = {} if option["keyword"] == "size" or "size" in kw else dict(size=(16, 12))
    plain = obscura.render(scene, ambient=0.5, buffers=["all"], **small, **kw)
    given = obscura.render(scene, ambient=0.5, buffers=["all"], **small, **kw, **{option["keyword"]: option["default"]})
    assert sorted(given.buffers) == sorted(plain.buffers)
    for name, plane in plain.buffers.items():
        assert given.buffers[name].tobytes() == plane.tobytes(), name
    base = ["plan", "builtin:cornell", *option["needs"]]
    assert cli(*base, option["flag"], option["default_text"]).stdout == cli(*base).stdout


@pytest.mark.parametrize("option", [o for o in KEYWORD_OPTIONS if o["range"]], ids=lambda o: o["keyword"])
def test_each_keyword_refuses_one_past_its_range_as_its_flag_does(cli, tmp_path, option):
    scene = obscura.load_scene("builtin:cornell")
    lo, hi = option["range"]
    for v in (lo - 1, hi + 1):
        with pytest.raises(ValueError) as e:
            obscura.render(scene, **{"size": (4, 4), **keywords_of(option["needs"]), option["keyword"]: v})
        assert f"{option['flag']}: expected a whole number from {lo} to {hi}" in str(e.value)
        p = cli("render", "builtin:cornell", *option["needs"], option["flag"], str(v), "--quiet", "--out", str(tmp_path), check=False)
        assert p.returncode == 1
        assert p.stderr.strip() == "obscura: error: " + str(e.value)


def test_a_keyword_not_in_the_table_is_refused_by_name():
    with pytest.raises(TypeError, match="'ao_sample'"):
        obscura.render(obscura.load_scene("builtin:cornell"), size=(4, 4), ao_sample=4)


def test_numpy_integers_are_whole_numbers_and_bools_are_not():
    scene = obscura.load_scene("builtin:cornell")
    frame = obscura.render(scene, size=(8, 8), ao="gtao", ao_samples=np.int64(8), ssaa=np.int32(2))
    assert frame.stats["ao"]["samples"] == 8 and frame.stats["ssaa"] == 2
    with pytest.raises(TypeError, match="ssaa"):
        obscura.render(scene, size=(8, 8), ssaa=True)


def test_the_command_lines_markdown_is_readmes_option_list(tmp_path):
    listed = run_cli("options", "--markdown").stdout
    assert readme_option_list().split("\n", 1)[1] == listed
    doc = tmp_path / "doc.md"
    doc.write_text("intro\n<!-- render options: generated by `make options` from apps/cli/render_options.cpp -->\nstale row\n"
                   "<!-- end of render options -->\nend\n")
    run_cli("options", "--readme", str(doc))
    assert listed in doc.read_text() and "stale row" not in doc.read_text() and doc.read_text().endswith("end\n")
    p = run_cli("options", "--readme", str(tmp_path / "none.md"), check=False)
    assert p.returncode == 2 and "none.md" in p.stderr
