"""Figures published in the paper, for side-by-side columns in this project's reports [s].

Source: A. Choi, D. Tong, D. Terzopoulos, J. Joo and M. K. Jawed, "Learning Neural Force Manifolds for Sim2Real
Robotic Symmetrical Paper Folding", IEEE Transactions on Automation Science and Engineering, 2024 — Table I,
"Offline trajectory computation times for papers and crease types [s]", measured on a single Intel i9-9900KF
CPU (Sec. VI, "Results and Analysis": "on average a 15x speed improvement over the SOTA baseline"). Copied
from the paper's LaTeX (and the project's ``reference/paper_tables.md``); nothing here is read from outside
the package at run time.

Table II ("influence of paper width", half fold; fold length mean +- sigma [cm] and spin error mean +- sigma
[deg] over 10 trials on the real robot, for the intuitive and SOTA baselines and the open- and closed-loop NFM)
is copied the same way into :data:`TABLE_II`; ``None`` is the paper's N/A (the SOTA baseline failed to fold
cardboard).

The paper labels the cardboard ``CA``; this project calls it ``CB``.
"""

from __future__ import annotations

__all__ = ["TABLE_I", "TABLE_II", "TABLE_II_METHODS", "TABLE_II_TARGET_CM", "TABLE_I_MACHINE",
           "TABLE_I_METHODS", "table_i"]

#: the machine of the paper's timings
TABLE_I_MACHINE = "Intel i9-9900KF (one CPU)"
#: row labels of Table I by this project's method names
TABLE_I_METHODS = {"sota": "Petrik et al. (SOTA baseline)", "nfm": "NFM + UCS (paper)"}
#: Table I: offline trajectory computation time [s] per scenario ``{paper}_{crease}`` and method
TABLE_I = {
    "A4_0.25": {"sota": 59.46, "nfm": 3.28},
    "A4_half": {"sota": 51.15, "nfm": 4.13},
    "US_0.20": {"sota": 68.14, "nfm": 1.80},
    "US_half": {"sota": 47.30, "nfm": 2.28},
    "CB_0.20": {"sota": 80.07, "nfm": 1.27},
    "CB_half": {"sota": 77.28, "nfm": 4.19},
    "OR_0.30": {"sota": 43.20, "nfm": 11.73},
}

#: Table II's column labels by this project's method names
TABLE_II_METHODS = {"intuitive": "INT", "sota": "SOTA", "nfm_open": "open-loop", "closed_loop": "closed-loop"}
#: Table II's target fold length C/2 per paper [cm], as printed
TABLE_II_TARGET_CM = {"A4": 14.85, "CB": 14.0}
#: Table II: {(paper, width [cm]): {method: {"fold_cm": (mean, sigma) | None, "spin_deg": (mean, sigma) | None}}}
TABLE_II = {
    ("A4", 2.5): {
        "intuitive": {"fold_cm": (10.89, 0.69), "spin_deg": (0.36, 1.65)},
        "sota": {"fold_cm": (14.66, 0.46), "spin_deg": (0.02, 0.65)},
        "nfm_open": {"fold_cm": (14.88, 0.07), "spin_deg": (0.48, 0.47)},
        "closed_loop": {"fold_cm": (14.83, 0.04), "spin_deg": (-0.23, 0.48)},
    },
    ("A4", 21.0): {
        "intuitive": {"fold_cm": (12.31, 0.63), "spin_deg": (6.56, 1.29)},
        "sota": {"fold_cm": (13.51, 0.13), "spin_deg": (1.68, 0.97)},
        "nfm_open": {"fold_cm": (14.74, 0.05), "spin_deg": (0.27, 0.44)},
        "closed_loop": {"fold_cm": (14.64, 0.07), "spin_deg": (0.35, 0.38)},
    },
    ("CB", 2.5): {
        "intuitive": {"fold_cm": (7.00, 0.45), "spin_deg": (0.07, 0.75)},
        "sota": {"fold_cm": None, "spin_deg": None},
        "nfm_open": {"fold_cm": (13.31, 0.14), "spin_deg": (-0.70, 0.31)},
        "closed_loop": {"fold_cm": (13.81, 0.08), "spin_deg": (-0.35, 0.82)},
    },
    ("CB", 21.0): {
        "intuitive": {"fold_cm": (5.88, 0.38), "spin_deg": (1.25, 1.43)},
        "sota": {"fold_cm": None, "spin_deg": None},
        "nfm_open": {"fold_cm": (12.8, 0.27), "spin_deg": (1.38, 1.06)},
        "closed_loop": {"fold_cm": (13.75, 0.19), "spin_deg": (1.45, 1.48)},
    },
}


def _key(paper: str, crease) -> tuple[str, str | float]:
    if isinstance(crease, str) and crease.strip().lower() == "half":
        return paper, "half"
    return paper, round(float(crease), 6)


def table_i(name: str) -> dict[str, float] | None:
    """Table I's times ``{"sota": s, "nfm": s}`` for scenario ``name`` (``A4_0.25``, ``US_0.2``, ``CB_half``).

    ``None`` for a scenario the paper did not time. The crease matches by value (``US_0.2`` is ``US_0.20``).
    """
    paper, _, crease = name.partition("_")
    try:
        want = _key(paper, crease)
    except ValueError:
        return None
    for key, times in TABLE_I.items():
        p, _, c = key.partition("_")
        if _key(p, c) == want:
            return dict(times)
    return None
