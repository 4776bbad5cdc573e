"""Shared fixtures: the command line to compare against, and a reader of its EXR files.

A test that cannot run here (a Python module it needs is missing) skips saying why, except under
OBSCURA_REQUIRE_PYTHON=1 (.ci/run sets it), where every skip is a failure: ctest sees only the
suite's exit status, so a skip inside a passing suite would otherwise pass CI unseen."""
import importlib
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


REQUIRE_VARIABLE = "OBSCURA_REQUIRE_PYTHON"


def required():
    """True when the environment makes a skip a failure (set to anything but "" or "0")."""
    return os.environ.get(REQUIRE_VARIABLE, "") not in ("", "0")


def require_module(name, why):
    """The module, or a skip (a failure under OBSCURA_REQUIRE_PYTHON) saying what is missing."""
    try:
        return importlib.import_module(name)
    except ImportError as e:
        message = f"Python module {name} is missing ({e}); {why}"
        if required():
            pytest.fail(f"{message} ({REQUIRE_VARIABLE} is set, so this is a failure, not a skip)", pytrace=False)
        pytest.skip(f"{message}; skipping (set {REQUIRE_VARIABLE}=1 to make this a failure)")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under OBSCURA_REQUIRE_PYTHON a skipped test, whatever skipped it, is reported failed."""
    outcome = yield
    report = outcome.get_result()
    if required() and report.skipped and not hasattr(report, "wasxfail"):
        report.outcome = "failed"
        report.longrepr = f"skipped under {REQUIRE_VARIABLE}=1: {report.longrepr}"


def read_exr(path):
    """Every channel of an EXR file in its stored type (float32 or uint32), by name, shape (h, w)."""
    oiio = require_module("OpenImageIO", "the EXR files cannot be read (python3-openimageio; make deps)")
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
