"""The L_gb hanging-test calibration: forward curve vs the exact elastica, inverse, and bad input."""

import json

import numpy as np
import pytest
from _cli import run_cli
from elastica import hanging_cantilever

from paperfold.lgb import MeasurementError, drop_ratio, lbar_from_drop_ratio, measure_lgb


@pytest.mark.parametrize("lbar", [0.5, 1.0, 2.0, 3.0, 4.5, 6.0])
def test_drop_ratio_matches_elastica(lbar):
    _, tz = hanging_cantilever(lbar)
    assert abs(drop_ratio(lbar) - (-tz / lbar)) < 1e-4


def test_small_deflection_limit():
    for lb in (0.1, 0.2):
        assert drop_ratio(lb) == pytest.approx(lb**3 / 16, rel=5e-3)


@pytest.mark.parametrize("lbar", [0.3, 1.3, 2.7, 5.9])
def test_inverse_is_identity(lbar):
    assert lbar_from_drop_ratio(drop_ratio(lbar)) == pytest.approx(lbar, rel=1e-6)


def test_measure_lgb_recovers_a_known_paper():
    # synthetic measurement: a 0.2 m strip of L_gb = 0.06 m hangs by eps(0.2 / 0.06)
    eps = drop_ratio(0.2 / 0.06)
    m = measure_lgb(0.2, [eps * 0.2])
    assert m.lgb == pytest.approx(0.06, rel=1e-6)
    several = measure_lgb(0.2, [eps * 0.2 - 0.001, eps * 0.2, eps * 0.2 + 0.001])
    assert several.lgb_std > 0 and several.lgb == pytest.approx(0.06, rel=0.02)


@pytest.mark.parametrize("drop,match", [(0.0, "positive"), (-0.01, "positive"), (0.31, "not smaller"),
                                        (0.2965, "beyond the calibrated range|flat")])
def test_bad_measurements_are_refused(drop, match):
    with pytest.raises(MeasurementError, match=match):
        measure_lgb(0.297, [drop])


def test_flat_region_refused_with_advice():
    # eps = 0.975: lbar ~ 10.5, a 1 mm reading error moves L_gb by more than 5 %
    with pytest.raises(MeasurementError, match="shorter strip"):
        measure_lgb(0.5, [0.975 * 0.5])


def test_cli_measure_lgb_json():
    r = run_cli("measure-lgb", "--length", "0.297", "--drop", "0.2794", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {"lgb", "lbar", "eps"} <= set(out)
    assert out["eps"] == pytest.approx(0.2794 / 0.297)
    assert out["lgb"] * out["lbar"] == pytest.approx(0.297)
    assert 0.04 < out["lgb"] < 0.06
    # cross-check against the exact elastica: the strip of that lbar hangs by eps
    _, tz = hanging_cantilever(out["lbar"])
    assert -tz / out["lbar"] == pytest.approx(out["eps"], abs=1e-4)


def test_cli_repeated_drops_and_errors():
    r = run_cli("measure-lgb", "--length", "0.297", "--drop", "0.279", "--drop", "0.2794", "--json")
    out = json.loads(r.stdout)
    assert len(out["lgb_each"]) == 2 and out["lgb_std"] > 0
    assert np.mean(out["lgb_each"]) == pytest.approx(out["lgb"])
    bad = run_cli("measure-lgb", "--length", "0.297", "--drop", "0.35")
    assert bad.returncode != 0 and "not smaller" in bad.stderr and "Traceback" not in bad.stderr


#: OpenBLAS kernels this test forces (those an AVX2 x86-64 machine can run; a kernel the CPU lacks is skipped)
KERNELS = ("Haswell", "Zen", "Sandybridge")


def test_whole_configured_curve_converges_under_each_blas_kernel():
    """The calibration curve of config.yaml (every strip at its resolution) is solved under each OpenBLAS
    kernel the test can force, and gives the same curve: no strip's convergence may hang on round-off."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    import yaml

    root = Path(__file__).resolve().parents[1]
    cal = yaml.safe_load((root / "config.yaml").read_text())["calibration"]
    code = ("import json, numpy as np; from paperfold.lgb import calibration_curve; "
            f"c = calibration_curve(np.linspace({cal['lbar_min']}, {cal['lbar_max']}, {cal['n_points']}), "
            f"{cal['n_edges']}); print(json.dumps(c['eps'].tolist()))")
    curves = {}
    for kernel in KERNELS:
        env = dict(os.environ, OPENBLAS_CORETYPE=kernel, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        if r.returncode < 0:  # the CPU cannot run this kernel (illegal instruction)
            continue
        assert r.returncode == 0, f"OPENBLAS_CORETYPE={kernel}: {r.stderr[-1500:]}"
        curves[kernel] = np.array(json.loads(r.stdout))
    assert len(curves) >= 2, f"no two kernels could run: {sorted(curves)}"
    ref = next(iter(curves.values()))
    assert np.all(np.diff(ref) > 0) and 0 < ref[0] < ref[-1] < 1  # the drop ratio grows with the length
    for kernel, eps in curves.items():
        np.testing.assert_allclose(eps, ref, rtol=1e-9, atol=1e-12, err_msg=kernel)


def test_a_strip_that_fails_from_flat_is_solved_by_continuation(monkeypatch):
    """Where the solve from the flat strip does not converge, the curve continues from the neighbouring strip
    and finds the same equilibrium."""
    from paperfold import lgb as calibration
    from paperfold.rod.statics import SolveError

    lbar = np.array([4.0, 4.1, 4.2])
    ref = calibration.calibration_curve(lbar, 100)
    real = calibration.solve_hanging_strip
    calls = []

    def flaky(length, n_edges, q0=None, **kw):
        calls.append((length, q0 is None))
        if length == 4.1 and q0 is None:
            raise SolveError("no convergence (forced by the test)")
        return real(length, n_edges, q0=q0, **kw)

    monkeypatch.setattr(calibration, "solve_hanging_strip", flaky)
    got = calibration.calibration_curve(lbar, 100)
    assert (4.1, False) in calls  # the continuation ran
    np.testing.assert_allclose(got["eps"], ref["eps"], rtol=1e-9)
    monkeypatch.setattr(calibration, "solve_hanging_strip",
                        lambda length, n_edges, q0=None, **kw: (_ for _ in ()).throw(SolveError("always")))
    with pytest.raises(SolveError):
        calibration.calibration_curve(lbar[:1], 100)
