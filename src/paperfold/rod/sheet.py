"""The whole sheet as one planar rod lying on the table, and the gripper that clamps its end.

Frame and units (docs/design.md section 1): nondimensional, lengths in the paper's true ``L_gb``; the sheet lies
flat from ``x = 0`` (the gripped end ``q_N``, the last node) to ``x = l / L_gb`` (the free end ``q_0``,
node 0). Weight per length 1 and ``k_b = 2`` for a uniform strip; a sheet whose width varies along the rod
(the square folded along its diagonal) has weight and bending stiffness proportional to its local width,
scaled by its widest section, so that ``L_gb`` keeps its meaning.

The gripper clamps the sheet's end at ``q_N`` with tangent angle ``pi - alpha`` (``alpha = 0`` flat, ``pi``
folded over). The clamp is a *ghost edge*: the rod has one more node, ``q_{N+1}``, one edge beyond the grip
along the clamp's tangent, weightless and never on the table; ``q_N`` and ``q_{N+1}`` are held. The bending
energy at ``q_N`` is that of the half Voronoi cell ``[l - dl/2, l]`` between the last edge's midpoint and
the clamp: ``EI (theta_g - theta_{N-1})^2 / dl``, twice an interior node's ``k_b`` for the same turning
angle. So the clamp angle acts at ``q_N`` itself. Clamping the last edge instead (its tangent set to the
grip's) holds the half edge ``[l - dl/2, l]`` straight: an error of the order of ``dl`` in the shape,
which made the far edge's sliding converge to first order only (60 mm slide: 59.05, 60.33, 60.96 mm with
50, 100, 200 edges; with the ghost edge 61.62, 61.65, 61.62 mm; ``benchmarks/convergence_execute.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paperfold.rod.model import Constraints, RodModel
from paperfold.units import KB_BAR, stretch_stiffness_bar

__all__ = ["DIAGONAL_PAPERS", "SheetSpec", "grip_constraints", "gripper_wrench", "sheet_profile", "width_profile"]

#: footprints a sheet can have along its rod
PROFILES = ("uniform", "diagonal")


#: papers folded corner to corner (the square origami sheet): their rod has the diagonal's width profile
DIAGONAL_PAPERS = ("OR",)


def sheet_profile(paper: str) -> str:
    """The width profile of a paper of the experiments: ``diagonal`` for the origami square, else ``uniform``."""
    return "diagonal" if paper in DIAGONAL_PAPERS else "uniform"


def width_profile(profile: str, s: np.ndarray, length: float) -> np.ndarray:
    """Width along the rod relative to the widest section [-], at arc lengths ``s`` from the free end.

    ``uniform``: a rectangle (1 everywhere). ``diagonal``: a square folded along its diagonal, the rod
    running corner to corner: the section at ``s`` is ``2 min(s, D - s)`` wide, ``D`` the diagonal.
    """
    s = np.asarray(s, dtype=float)
    if profile == "uniform":
        return np.ones_like(s)
    if profile == "diagonal":
        return 2.0 * np.minimum(s, length - s) / length
    raise ValueError(f"unknown width profile {profile!r}; known: {', '.join(PROFILES)}")


@dataclass(frozen=True)
class SheetSpec:
    """A sheet to simulate: its length [m], ``L_gb`` [m], thickness [m] (axial compliance only), width
    profile, and the rod's resolution (at least ``min_edges`` edges, and edges no longer than ``max_edge_m``).
    """

    length_m: float
    lgb_m: float
    profile: str = "uniform"
    thickness_m: float = 1e-4
    min_edges: int = 100
    max_edge_m: float = 0.002

    def __post_init__(self) -> None:
        for f in ("length_m", "lgb_m", "thickness_m", "max_edge_m"):
            v = getattr(self, f)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"sheet {f} must be positive, got {v!r}")
        if self.min_edges < 4:
            raise ValueError(f"a sheet needs at least 4 edges, got min_edges={self.min_edges}")
        if self.profile not in PROFILES:
            raise ValueError(f"unknown width profile {self.profile!r}; known: {', '.join(PROFILES)}")

    @property
    def n_edges(self) -> int:
        return max(self.min_edges, int(np.ceil(self.length_m / self.max_edge_m - 1e-9)))

    @property
    def length_bar(self) -> float:
        return self.length_m / self.lgb_m

    def model(self) -> RodModel:
        """The rod in nondimensional units: the sheet's ``N`` edges and the clamp's ghost edge (module
        docstring), ``N + 2`` nodes."""
        n = self.n_edges
        length = self.length_bar
        dl = length / n
        s_nodes = dl * np.arange(n + 1)
        # lumped weights: the width integrated over each node's half edges (exact for piecewise-linear width);
        # the ghost node q_{N+1} weighs nothing
        s_mid = 0.5 * (s_nodes[1:] + s_nodes[:-1])
        w_edge = width_profile(self.profile, s_mid, length) * dl
        weights = np.zeros(n + 2)
        weights[:n] += 0.5 * w_edge
        weights[1:n + 1] += 0.5 * w_edge
        # bending stiffness of the interior nodes q_1..q_{N-1}, and of the clamp's half cell at q_N: twice
        # the stiffness (module docstring) at the half cell's middle, l - dl / 4
        kb = KB_BAR * width_profile(self.profile, np.append(s_nodes[1:-1], length - 0.25 * dl), length)
        kb[-1] *= 2.0
        # the axial stiffness only keeps the sheet inextensible (k_s / k_b ~ (L_gb / h)^2); it is kept at
        # the widest section's value along a tapering sheet
        ks = stretch_stiffness_bar(self.lgb_m, self.thickness_m)
        return RodModel(n_edges=n + 1, dl=dl, ks=ks, kb=kb, node_weights=weights)

    def flat(self) -> np.ndarray:
        """Node positions of the flat rod: the sheet's ``q_0`` at ``x = l`` to ``q_N`` at the origin, then the
        ghost node ``q_{N+1}`` one edge beyond it (module docstring)."""
        n = self.n_edges
        x = self.length_bar * (1.0 - np.arange(n + 2) / n)
        return np.column_stack([x, np.zeros(n + 2)])


def grip_constraints(model: RodModel, x_bar: float, z_bar: float, alpha: float) -> Constraints:
    """The gripper's clamp of a :meth:`SheetSpec.model` rod: ``q_N = (x, z)`` and the ghost node ``q_{N+1}``
    one edge beyond it along the tangent angle ``pi - alpha`` (module docstring)."""
    n = model.n_edges - 1  # q_N: the last node of the sheet; q_{N+1} the ghost
    p = np.array([x_bar, z_bar], dtype=float)
    into = np.array([np.cos(alpha), -np.sin(alpha)])  # from q_N back into the sheet
    return Constraints([n, n + 1], [p, p - model.dl * into])


def gripper_wrench(q: np.ndarray, reactions: np.ndarray) -> tuple[np.ndarray, float]:
    """Force ``(F_x, F_z)`` and moment about ``q_N`` (counter-clockwise positive) that the gripper exerts on
    the sheet, from the reactions of :func:`grip_constraints`' two nodes (``q_N`` first, then the ghost
    ``q_{N+1}``, the rod's last node)."""
    force = reactions[0] + reactions[1]
    arm = q[-1] - q[-2]
    moment = float(arm[0] * reactions[1][1] - arm[1] * reactions[1][0])
    return force, moment
