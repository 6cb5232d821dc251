"""Measuring a paper's ``L_gb`` from a hanging test (paper Sec. VI-A, Fig. 8).

Clamp the sheet horizontally along one edge, let it hang, measure the vertical drop ``l_h`` of the free
edge and the hanging length ``l``. The drop ratio ``eps = l_h / l`` depends only on ``lbar = l / L_gb``;
this module computes that curve with the project's DER solver and inverts it: ``L_gb = l / lbar``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from scipy.optimize import brentq
from tqdm import tqdm

from paperfold.provenance import atomic_path, dumps, provenance_record
from paperfold.rod.cantilever import HangingStrip, solve_hanging_strip
from paperfold.rod.statics import SolveError

__all__ = [
    "CALIBRATION_EDGES",
    "MAX_LBAR",
    "LgbMeasurement",
    "MeasurementError",
    "calibration_curve",
    "drop_ratio",
    "lbar_from_drop_ratio",
    "measure_lgb",
]

#: edges of the DER strip for the calibration; the tip error vs the exact elastica is below 3e-5 of the
#: length for lbar <= 6 at this resolution (tests/test_calibration.py)
CALIBRATION_EDGES = 400
#: the largest lbar the inversion searches (eps ~ 0.97 there: far beyond any useful measurement)
MAX_LBAR = 12.0
#: a drop ratio that determines L_gb to worse than this relative uncertainty is refused
MAX_RELATIVE_UNCERTAINTY = 0.05


def drop_ratio(lbar: float, n_edges: int = CALIBRATION_EDGES) -> float:
    """Drop ratio ``eps = l_h / l`` [-] of a strip of nondimensional length ``lbar`` [-]."""
    if not lbar > 0:
        raise ValueError(f"lbar must be positive, got {lbar!r}")
    return solve_hanging_strip(float(lbar), n_edges).drop_ratio


def calibration_curve(lbar: np.ndarray, n_edges: int = CALIBRATION_EDGES) -> dict[str, np.ndarray]:
    """The curve ``eps(lbar)`` and the tip position (``x/l``, ``z/l``) on a grid of ``lbar`` values."""
    lbar = np.asarray(lbar, dtype=float)
    tips, prev = [], None
    for lb in lbar:
        strip = _solve_strip(float(lb), n_edges, prev)
        tips.append(strip.tip / lb)
        prev = strip
    tips = np.array(tips)
    return {"lbar": lbar, "eps": -tips[:, 1], "tip_x_over_l": tips[:, 0], "tip_z_over_l": tips[:, 1]}


def _solve_strip(lbar: float, n_edges: int, neighbour: HangingStrip | None) -> HangingStrip:
    """One strip of the curve: from the flat strip, and where that does not converge, by continuation from the
    neighbouring strip's shape stretched to this length (the same nodes at the same fractions of the length)."""
    try:
        return solve_hanging_strip(lbar, n_edges)
    except SolveError:
        if neighbour is None:
            raise
    q0 = neighbour.equilibrium.q * (lbar / neighbour.length)
    return solve_hanging_strip(lbar, n_edges, q0=q0)


class MeasurementError(ValueError):
    """A hanging-test measurement that cannot give ``L_gb``."""


def lbar_from_drop_ratio(eps: float, n_edges: int = CALIBRATION_EDGES, xtol: float = 1e-12) -> float:
    """Invert the calibration curve: the ``lbar`` whose drop ratio is ``eps`` (Brent's method on DER)."""
    if not 0.0 < eps < 1.0:
        raise MeasurementError(f"drop ratio eps = l_h / l must lie in (0, 1), got {eps!r}")
    eps_max = drop_ratio(MAX_LBAR, n_edges)
    if eps >= eps_max:
        raise MeasurementError(
            f"drop ratio eps = {eps:.4f} is beyond the calibrated range (eps({MAX_LBAR:g}) = {eps_max:.4f}); "
            "the strip hangs almost vertically and L_gb is not determined: measure a shorter strip"
        )
    # small-deflection theory eps = lbar^3 / 16 over-predicts the drop, so it bounds lbar from below
    lo = min((16.0 * eps) ** (1.0 / 3.0), MAX_LBAR) * 0.999
    def f(lb: float) -> float:
        return drop_ratio(lb, n_edges) - eps

    hi = min(2.0 * lo, MAX_LBAR)
    while f(hi) < 0.0:
        lo, hi = hi, min(2.0 * hi, MAX_LBAR)
    return float(brentq(f, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps))


@dataclass(frozen=True)
class LgbMeasurement:
    """``L_gb`` from one or more hanging tests of the same strip length.

    ``lgb`` is the mean over the drops, ``lgb_std`` their sample standard deviation (0 for one drop) and
    ``relative_uncertainty`` what the stated drop-reading uncertainty alone does to ``L_gb``.
    """

    length: float
    drops: tuple[float, ...]
    eps: tuple[float, ...]
    lbar: tuple[float, ...]
    lgbs: tuple[float, ...]
    drop_uncertainty: float
    relative_uncertainty: tuple[float, ...] = field(default=())

    @property
    def lgb(self) -> float:
        return float(np.mean(self.lgbs))

    @property
    def lgb_std(self) -> float:
        return float(np.std(self.lgbs, ddof=1)) if len(self.lgbs) > 1 else 0.0

    def as_dict(self) -> dict:
        out = {
            "lgb": self.lgb,
            "lbar": self.length / self.lgb,
            "eps": float(np.mean(self.eps)),
            "length": self.length,
            "drop_uncertainty": self.drop_uncertainty,
            "relative_uncertainty": max(self.relative_uncertainty),
        }
        if len(self.drops) > 1:
            out.update(
                lgb_std=self.lgb_std,
                drops=list(self.drops),
                lgb_each=list(self.lgbs),
                lbar_each=list(self.lbar),
                eps_each=list(self.eps),
            )
        return out


def measure_lgb(
    length: float, drops, drop_uncertainty: float = 1e-3, n_edges: int = CALIBRATION_EDGES
) -> LgbMeasurement:
    """``L_gb`` [m] from the hanging length ``length`` [m] and measured drop(s) ``l_h`` [m].

    ``drop_uncertainty`` [m] is how well a drop is read (1 mm by default); a measurement whose ``L_gb``
    that uncertainty would move by more than 5 % is refused with advice to use a shorter strip.
    """
    drops = tuple(float(d) for d in np.atleast_1d(drops))
    if not drops:
        raise MeasurementError("give at least one measured drop")
    if not length > 0:
        raise MeasurementError(f"the hanging length must be positive, got {length!r} m")
    if not drop_uncertainty > 0:
        raise MeasurementError(f"drop uncertainty must be positive, got {drop_uncertainty!r} m")
    eps_l, lbar_l, lgb_l, rel_l = [], [], [], []
    for d in drops:
        if not d > 0:
            raise MeasurementError(f"a drop must be positive (the free edge hangs below the clamp), got {d!r} m")
        if d >= length:
            raise MeasurementError(
                f"drop {d!r} m is not smaller than the hanging length {length!r} m: the free edge cannot hang "
                "lower than the strip is long; check that the drop is the vertical distance clamp -> free edge"
            )
        eps = d / length
        lbar = lbar_from_drop_ratio(eps, n_edges)
        # sensitivity of lbar to eps (central difference on the forward map)
        h = 1e-3 * lbar
        slope = (drop_ratio(lbar + h, n_edges) - drop_ratio(lbar - h, n_edges)) / (2 * h)
        rel = (drop_uncertainty / length) / slope / lbar
        if rel > MAX_RELATIVE_UNCERTAINTY:
            good = 2.0 * length / lbar  # a strip of lbar ~ 2 hangs at eps ~ 0.4, where the curve is steep
            raise MeasurementError(
                f"drop ratio eps = {eps:.4f} lies where the calibration curve is flat: a {drop_uncertainty * 1e3:g} mm "
                f"error in the drop moves L_gb by {100 * rel:.1f} % (limit {100 * MAX_RELATIVE_UNCERTAINTY:g} %). "
                f"Measure a shorter strip: about {good:.3f} m hanging length suits this paper (eps near 0.4)."
            )
        eps_l.append(eps)
        lbar_l.append(lbar)
        lgb_l.append(length / lbar)
        rel_l.append(rel)
    return LgbMeasurement(
        length=float(length),
        drops=drops,
        eps=tuple(eps_l),
        lbar=tuple(lbar_l),
        lgbs=tuple(lgb_l),
        drop_uncertainty=float(drop_uncertainty),
        relative_uncertainty=tuple(rel_l),
    )


def write_curve(path, lbar_min: float, lbar_max: float, n_points: int, n_edges: int = CALIBRATION_EDGES,
                config: dict | None = None) -> None:
    """Compute the calibration curve and write it as parquet with units and provenance metadata."""
    if not (0 < lbar_min < lbar_max) or n_points < 2:
        raise ValueError(f"need 0 < lbar_min < lbar_max and n_points >= 2, got {lbar_min}, {lbar_max}, {n_points}")
    grid = np.linspace(lbar_min, lbar_max, n_points)
    rows = [calibration_curve([lb], n_edges) for lb in tqdm(grid, desc="L_gb calibration curve", unit="strip")]
    curve = {k: np.concatenate([r[k] for r in rows]) for k in rows[0]}
    units = {"lbar": "l / L_gb [-]", "eps": "l_h / l [-]", "tip_x_over_l": "[-]", "tip_z_over_l": "[-]"}
    schema = pa.schema([pa.field(k, pa.float64(), metadata={"unit": u}) for k, u in units.items()])
    table = pa.table({k: curve[k] for k in units}, schema=schema)
    meta = provenance_record(config or {"lbar_min": lbar_min, "lbar_max": lbar_max, "n_points": n_points,
                                        "n_edges": n_edges}, code=("paperfold.lgb",), kind="curve")
    table = table.replace_schema_metadata({"paperfold.provenance": dumps(meta)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


