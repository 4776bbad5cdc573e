"""Shared fixtures: the command line to compare against, and a reader of its EXR files."""
import os
import subprocess

import numpy as np
import pytest

SOURCE_DIR = os.environ.get("OBSCURA_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("OBSCURA_CLI", os.path.join(SOURCE_DIR, "build", "bin", "obscura"))


def run_cli(*args, check=True):
    """Runs the obscura command line; returns the CompletedProcess (text)."""
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"obscura {' '.join(args)} failed ({p.returncode}): {p.stderr}")
    return p


def read_exr(path):
    """Every channel of an EXR file in its stored type (float32 or uint32), by name, shape (h, w)."""
    oiio = pytest.importorskip("OpenImageIO")
    inp = oiio.ImageInput.open(path)
    assert inp, oiio.geterror()
    spec = inp.spec()
    out = {}
    for c, name in enumerate(spec.channelnames):
        stored = spec.channelformat(c) if spec.channelformats else spec.format
        fmt = oiio.UINT if stored == oiio.TypeDesc(oiio.UINT) else oiio.FLOAT
        px = np.asarray(inp.read_image(0, 0, c, c + 1, fmt))
        out[name] = px.reshape(spec.height, spec.width)
    inp.close()
    return out


@pytest.fixture(scope="session")
def cli():
    assert os.path.exists(CLI), f"the obscura command line is not built: {CLI}"
    return run_cli
