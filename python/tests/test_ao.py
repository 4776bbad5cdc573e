"""reference_ao, score and study(custom=): the metrics against NumPy's, and custom estimators
scored against the same reference as the built-in methods."""
import math
import numpy as np
import pytest

import obscura

SIZE = (64, 40)
REF_SAMPLES = 64


@pytest.fixture(scope="module")
def scene():
    return obscura.load_scene("builtin:cornell")


@pytest.fixture(scope="module")
def reference(scene):
    ao, stderr = obscura.reference_ao(scene, SIZE, samples=REF_SAMPLES)
    covered = obscura.render(scene, size=SIZE, buffers=["Z"]).covered
    return ao, stderr, covered


def test_reference_planes(reference):
    ao, stderr, covered = reference
    assert ao.shape == (SIZE[1], SIZE[0]) and ao.dtype == np.float32 and not ao.flags.writeable
    assert np.all((ao >= 0) & (ao <= 1)) and np.all(stderr >= 0)
    assert covered.any() and not covered.all()


def test_reference_from_a_frame_equals_the_reference_from_its_size(scene, reference):
    frame = obscura.render(scene, size=SIZE, ao="gtao")
    ao, _ = obscura.reference_ao(scene, frame, samples=REF_SAMPLES)
    assert ao.tobytes() == reference[0].tobytes()


def test_score_is_the_metrics_of_the_definition(reference):
    ref, _, mask = reference
    rng = np.random.default_rng(1)
    est = np.clip(ref + rng.normal(0, 0.08, ref.shape), 0, 1).astype(np.float32)
    m = obscura.score(est, ref, mask)
    e = est[mask].astype(np.float64) - ref[mask].astype(np.float64)
    assert m["pixels"] == mask.sum()
    assert m["rmse"] == pytest.approx(np.sqrt(np.mean(e * e)), rel=1e-12)
    assert m["mae"] == pytest.approx(np.mean(np.abs(e)), rel=1e-12)
    assert m["bias"] == pytest.approx(np.mean(e), rel=1e-9, abs=1e-15)
    assert m["over_0.1"] == pytest.approx(np.mean(np.abs(e) > 0.1), rel=1e-12)
    with pytest.raises(ValueError):
        obscura.score(est[:-1], ref, mask)
    bad = est.copy()
    bad[mask.nonzero()[0][0], mask.nonzero()[1][0]] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        obscura.score(bad, ref, mask)


def test_custom_estimators_score_against_the_studys_reference(scene, reference, tmp_path):
    ref, _, mask = reference
    seen = {}

    def exact(Z, N, view):
        seen["shapes"] = (Z.shape, N.shape, view.width, view.height, view.ao_radius)
        return ref

    def zeros(Z, N, view):
        return np.zeros_like(Z)

    rows = obscura.study(scene, methods=["gtao"], samples=[4], size=SIZE, reference_samples=REF_SAMPLES, runs=1,
                         out=str(tmp_path), custom={"exact": exact, "zeros": zeros})
    by_name = {r["method"]: r for r in rows}
    assert set(by_name) == {"gtao", "exact", "zeros"}
    # The study's radius: the default, 5% of the Cornell box's bounding-sphere radius sqrt(3), as float32.
    assert seen["shapes"][:4] == ((SIZE[1], SIZE[0]), (SIZE[1], SIZE[0], 3), SIZE[0], SIZE[1])
    assert seen["shapes"][4] == float(np.float32(0.05 * math.sqrt(3)))
    assert by_name["exact"]["rmse"] == 0.0 and by_name["exact"]["mae"] == 0.0 and by_name["exact"]["custom"]
    r = ref[mask].astype(np.float64)
    assert by_name["zeros"]["rmse"] == pytest.approx(np.sqrt(np.mean(r * r)), rel=1e-12)
    assert by_name["zeros"]["bias"] == pytest.approx(-np.mean(r), rel=1e-12)
    assert by_name["exact"]["pareto"]  # no error at all: nothing dominates it
    svg = (tmp_path / "study.svg").read_text()
    assert "exact" in svg and "zeros" in svg  # on the same plot


def test_custom_estimator_inputs_are_the_reference_frames_planes(scene, tmp_path):
    got = {}

    def keep(Z, N, view):
        got["Z"], got["N"], got["zfar"] = Z, N, view.zfar
        with pytest.raises(ValueError):
            Z[0, 0] = 0  # read-only: one run cannot change the next run's input
        return np.zeros_like(Z)

    obscura.study(scene, methods=[], size=SIZE, reference_samples=4, runs=1, out=str(tmp_path), custom={"keep": keep})
    frame = obscura.render(scene, size=SIZE, buffers=["Z", "N"])
    assert got["Z"].tobytes() == frame.buffers["Z"].tobytes()
    assert got["N"].tobytes() == frame.buffer("N").tobytes()
    assert np.array_equal(got["Z"] < got["zfar"], frame.covered)


def test_bad_custom_estimators_are_refused(scene, tmp_path):
    base = dict(methods=[], size=SIZE, reference_samples=4, runs=1, out=str(tmp_path))
    with pytest.raises(ValueError, match="built-in"):
        obscura.study(scene, **base, custom={"gtao": lambda Z, N, v: Z})
    with pytest.raises(ValueError, match="letters"):
        obscura.study(scene, **base, custom={"my/estimator": lambda Z, N, v: Z})
    with pytest.raises(TypeError):
        obscura.study(scene, **base, custom={"x": 3})
    with pytest.raises(ValueError, match="returned a 4x4 plane"):
        obscura.study(scene, **base, custom={"small": lambda Z, N, v: np.zeros((4, 4))})
    with pytest.raises(ValueError, match="non-finite"):
        obscura.study(scene, **base, custom={"nan": lambda Z, N, v: np.full(Z.shape, np.nan)})
    with pytest.raises(ZeroDivisionError):
        obscura.study(scene, **base, custom={"boom": lambda Z, N, v: 1 / 0})
    with pytest.raises(ValueError, match="--runs"):
        obscura.study(scene, **dict(base, runs=0))
