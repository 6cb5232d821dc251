"""Figures published in the paper, for side-by-side columns in this project's reports [s].

Source: A. Choi, D. Tong, D. Terzopoulos, J. Joo and M. K. Jawed, "Learning Neural Force Manifolds for Sim2Real
Robotic Symmetrical Paper Folding", IEEE Transactions on Automation Science and Engineering, 2024 — Table I,
"Offline trajectory computation times for papers and crease types [s]", measured on a single Intel i9-9900KF
CPU (Sec. VI, "Results and Analysis": "on average a 15x speed improvement over the SOTA baseline"). Copied
from the paper's LaTeX (and the project's ``reference/paper_tables.md``); nothing here is read from outside
the package at run time.

The paper labels the cardboard ``CA``; this project calls it ``CB``.
"""

from __future__ import annotations

__all__ = ["TABLE_I", "TABLE_I_MACHINE", "TABLE_I_METHODS", "table_i"]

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
