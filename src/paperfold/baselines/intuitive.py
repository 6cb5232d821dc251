"""The paper's "intuitive baseline": the gripper traces a half circle of radius ``R = C / 2`` [m].

Paper Sec. VI-B (eq. of ``tau_B``): with ``d theta = pi / M`` the path is
``{(R cos(i d theta), R sin(i d theta), i d theta) : i = 0..M}``, ``M = 250``: the path that would fold the sheet
if its far end were pinned to the table. It knows nothing of the sheet's mechanics (no forces, no ``L_gb``).

In this project's frame (docs/design.md section 1: origin at the initial grip, folding towards ``+x``, ``z`` up) the
circle's centre is ``(R, 0)`` and the path runs from the grip at the origin over the top to ``(C, 0)``:
``x = R - R cos(i d theta)``, ``z = R sin(i d theta)``, ``alpha = i d theta`` (0 flat, ``pi`` folded over).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paperfold.rod.elastica import BaselineError

__all__ = ["M_POINTS", "IntuitivePath", "intuitive_path"]

#: the paper's number of arc steps M (M + 1 points)
M_POINTS = 250


@dataclass(frozen=True, eq=False)
class IntuitivePath:
    """A half-circle gripper path [m, rad]: ``x``, ``z`` of the grip, ``alpha`` its angle, for crease ``c``."""

    x: np.ndarray
    z: np.ndarray
    alpha: np.ndarray
    c: float

    @property
    def radius(self) -> float:
        """``R = C / 2`` [m]."""
        return 0.5 * self.c

    def __len__(self) -> int:
        return len(self.x)


def intuitive_path(c: float, m: int = M_POINTS) -> IntuitivePath:
    """The half circle of radius ``c / 2`` [m] from the grip at the origin to ``(c, 0)``, in ``m`` steps.

    Raises :class:`~paperfold.rod.elastica.BaselineError` for a crease ``c`` that is not a finite positive
    distance or an ``m`` below 1.
    """
    if not (isinstance(c, (int, float, np.floating, np.integer)) and np.isfinite(c) and c > 0):
        raise BaselineError(f"crease target C must be a finite positive distance in metres, got {c!r}")
    if int(m) != m or m < 1:
        raise BaselineError(f"the number of arc steps M must be a positive integer, got {m!r}")
    r = 0.5 * float(c)
    theta = np.arange(int(m) + 1) * (np.pi / int(m))
    x = r - r * np.cos(theta)
    z = r * np.sin(theta)
    x[-1], z[-1] = 2.0 * r, 0.0  # exactly on the table at C (cos, sin of pi are off by one ulp)
    return IntuitivePath(x=x, z=z, alpha=theta, c=float(c))
