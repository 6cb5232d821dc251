"""Force-manifold samples against the tests' own continuous elastica of the suspended region."""

import json
from pathlib import Path

import numpy as np
import pytest
from _cli import run_cli
from elastica import suspended_region

from paperfold.manifold import sampling as sm
from paperfold.manifold.dataset import load_sample_config

ROOT = Path(__file__).resolve().parents[2]
CFG = load_sample_config()


def _check(st, ref):
    """The issue's tolerances: alpha 1e-3 rad, l_s 0.2 %, lambda 0.5 % where 0.05 <= lambda < 1.

    In the low-lambda canyons (lambda < 0.05) a relative error diverges as lambda -> 0; there the
    tolerance is the absolute error the 0.5 % allows at lambda = 0.05 (2.5e-4).
    """
    assert abs(st.alpha - ref["alpha"]) < 1e-3
    assert abs(st.ls - ref["ls"]) / ref["ls"] < 2e-3
    if ref["lambda"] < 1:
        assert abs(st.lam - ref["lambda"]) <= 0.005 * max(ref["lambda"], 0.05)


@pytest.fixture(scope="module")
def families():
    return {ls: sm.trace_family(ls, CFG) for ls in (1.0, 2.5, 4.0, 5.5, 6.8)}


@pytest.mark.parametrize("ls", [1.0, 2.5, 4.0, 5.5, 6.8])
def test_rows_match_continuous_elastica(families, ls):
    valid = [st for st in families[ls].states if st.reject_reason() is None]
    assert len(valid) > 20
    picked = valid[:: max(1, len(valid) // 10)]
    for st in picked:
        ref = suspended_region(tuple(st.grip), st.q[1:])
        _check(st, ref)


@pytest.mark.parametrize("ls", [1.0, 4.0, 6.8])
def test_largest_curvature_matches_the_continuous_elastica(families, ls):
    """kappa_bar_max (the dataset's bending column) is the largest |m| / k_b of the continuous heavy elastica through
    the same grip, to 1 % (the DER's turning angles over its edges, O(dl^2) from the continuous curvature)."""
    valid = [st for st in families[ls].states if st.reject_reason() is None]
    for st in valid[:: max(1, len(valid) // 6)]:
        ref = suspended_region(tuple(st.grip), st.q[1:])
        assert st.kappa_max == pytest.approx(ref["kappa_max"], rel=1e-2)
    row = sm._row(valid[0])
    assert row[sm.SAMPLE_COLUMNS.index("kappa_bar_max")] == valid[0].kappa_max > 0


def test_family_runs_from_barely_lifted_to_folded_over(families):
    fam = [st for st in families[4.0].states if st.reject_reason() is None]
    lam = np.array([st.lam for st in fam])
    alpha = np.array([st.alpha for st in fam])
    fn = np.array([st.fn for st in fam])
    assert lam[0] > 5 and fn[0] < 0.3 * 4.0  # gripper carries most of the weight, lambda large
    assert alpha[0] < 0.5 and alpha[-1] > 2.5  # from nearly flat to folded over
    assert np.all(np.diff(fn) > 0)  # the table carries more and more of the weight along the family
    assert fam[-1].grip[0] > 4.0


def test_validity_rules_hold_on_every_kept_state(families):
    for fam in families.values():
        for st in fam.states:
            if st.reject_reason() is None:
                assert st.fn >= 0
                assert st.q[2:, 1].min() >= -1e-9 * st.ls
                th = st.tangent_angles()
                assert th.min() >= -np.pi / 2 - 1e-9 and th.max() <= np.pi + 1e-9


def test_simulate_point_matches_elastica_and_the_family():
    st = sm.simulate_point(2.0, 2.0, CFG)
    ref = suspended_region((2.0, 2.0), st.q[1:])
    _check(st, ref)
    assert np.allclose(st.grip, [2.0, 2.0])


def test_cli_simulate_point_json():
    r = run_cli("simulate-point", "--x-bar", "3.0", "--z-bar", "2.5", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"x_bar", "z_bar", "lambda", "alpha", "ls_bar", "ft_bar", "fn_bar", "fx_bar", "converged"}
    assert out["converged"] is True
    assert out["lambda"] == pytest.approx(out["ft_bar"] / out["fn_bar"])


@pytest.mark.parametrize("x,z,match", [(2.0, -0.5, "not above the table"), (-1.0, 1.0, "x_bar"),
                                       (12.0, 1.0, "beyond"), (0.01, 0.02, "flat state")])
def test_cli_simulate_point_invalid(x, z, match):
    r = run_cli("simulate-point", "--x-bar", str(x), "--z-bar", str(z))
    assert r.returncode != 0
    assert match in r.stderr and "Traceback" not in r.stderr
