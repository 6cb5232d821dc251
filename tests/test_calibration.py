"""The L_gb hanging-test calibration: forward curve vs the exact elastica, inverse, and bad input."""

import json

import numpy as np
import pytest
from _cli import run_cli
from elastica import hanging_cantilever

from paperfold.calibration import MeasurementError, drop_ratio, lbar_from_drop_ratio, measure_lgb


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
