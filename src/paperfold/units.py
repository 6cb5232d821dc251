"""Units and scaling: the gravito-bending length ``L_gb`` and the project's nondimensional units.

In nondimensional units lengths are in ``L_gb``, forces in ``rho g A L_gb`` and energies in
``rho g A L_gb^2``; then the weight per length is 1 and ``k_b = 2`` (since ``L_gb^3 = k_b / (2 rho g A)``),
so one nondimensional simulation serves every paper (docs/design.md section 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paperfold.defaults import PENALTY_LS_BAR

__all__ = [
    "KB_BAR",
    "WEIGHT_BAR",
    "G",
    "Material",
    "Paper",
    "gravito_bending_length",
    "stretch_stiffness_bar",
]

#: standard gravity [m/s^2]
G = 9.81
#: bending stiffness in nondimensional units
KB_BAR = 2.0
#: weight per unit length in nondimensional units
WEIGHT_BAR = 1.0
def gravito_bending_length(E: float, h: float, rho: float, g: float = G) -> float:
    """Gravito-bending length ``L_gb = (E h^2 / (24 rho g))^(1/3)`` [m] (paper eq. 3)."""
    for name, v in (("E", E), ("h", h), ("rho", rho), ("g", g)):
        if not v > 0:
            raise ValueError(f"{name} must be positive, got {v!r}")
    return float(np.cbrt(E * h * h / (24.0 * rho * g)))


def stretch_stiffness_bar(lgb: float, h: float) -> float:
    """Nondimensional stretching stiffness ``k_s / (rho g A L_gb) = 24 (L_gb / h)^2`` [-]."""
    if not (lgb > 0 and h > 0):
        raise ValueError(f"L_gb and h must be positive, got L_gb={lgb!r}, h={h!r}")
    return 24.0 * (lgb / h) ** 2


@dataclass(frozen=True)
class Material:
    """A homogeneous sheet: Young's modulus E [Pa], thickness h [m], density rho [kg/m^3], width w [m]."""

    E: float
    h: float
    rho: float
    w: float = 0.21
    g: float = G

    @property
    def area(self) -> float:
        """Cross-section ``A = w h`` [m^2]."""
        return self.w * self.h

    @property
    def ks(self) -> float:
        """Stretching stiffness ``k_s = E A`` [N]."""
        return self.E * self.area

    @property
    def kb(self) -> float:
        """Bending stiffness ``k_b = E w h^3 / 12`` [N m^2]."""
        return self.E * self.w * self.h**3 / 12.0

    @property
    def weight_per_length(self) -> float:
        """``rho g A`` [N/m]."""
        return self.rho * self.g * self.area

    @property
    def lgb(self) -> float:
        """Gravito-bending length [m]."""
        return gravito_bending_length(self.E, self.h, self.rho, self.g)

    @property
    def force_scale(self) -> float:
        """Force unit of the nondimensional system ``rho g A L_gb`` [N]."""
        return self.weight_per_length * self.lgb

    @classmethod
    def from_lgb(cls, lgb: float, h: float = 1e-4, rho: float = 800.0, w: float = 0.21, g: float = G):
        """A material with the given ``L_gb`` [m] (Young's modulus solved from eq. 3)."""
        if not lgb > 0:
            raise ValueError(f"L_gb must be positive, got {lgb!r}")
        return cls(E=24.0 * rho * g * lgb**3 / h**2, h=h, rho=rho, w=w, g=g)


@dataclass(frozen=True)
class Paper:
    """A paper of the experiments: length l [m] along the fold direction, width w [m], ``L_gb`` [m]."""

    name: str
    length: float
    width: float
    lgb: float
    penalty_ls_bar: float = PENALTY_LS_BAR

    def __post_init__(self) -> None:
        for f in ("length", "width", "lgb"):
            if not getattr(self, f) > 0:
                raise ValueError(f"paper {self.name!r}: {f} must be positive, got {getattr(self, f)!r}")

    def to_bar(self, length_m):
        """Lengths [m] -> nondimensional [-]."""
        return np.asarray(length_m) / self.lgb

    def from_bar(self, length_bar):
        """Nondimensional lengths [-] -> [m]."""
        return np.asarray(length_bar) * self.lgb
