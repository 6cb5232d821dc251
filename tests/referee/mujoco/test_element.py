"""MuJoCo's flex shell element in isolation (docs/referee3d.md, "The shell element"): its bending energy and its
clamp, from the bending matrices MuJoCo compiles (``model.flex_bending``, one 4 x 4 block per interior edge, the
force ``-B x``), against Kirchhoff plate theory and the Euler-Bernoulli cantilever. No time stepping: each check
is a quadratic form or one linear solve, a few milliseconds."""

import numpy as np
import pytest

from paperfold.referee.mujoco.model import (
    RIBBON_BENDING_FACTOR,
    MeshSpec,
    SheetMesh,
    ribbon_mesh,
    sheet_spec,
    strip_mesh,
)

E, H, RHO, G = 2.08e9, 1e-4, 800.0, 9.81
D = E * H**3 / 12


def _stiffness(mesh: SheetMesh, young: float = E) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's bending stiffness assembled on one coordinate ``(n, n)``, and each interior edge's midpoint."""
    m = sheet_spec(mesh, young=young, thickness_m=H, density=RHO, mu_table=0.0, table=False).compile()
    b = m.flex_bending.reshape(-1, 17)
    edge, flap = m.flex_edge.reshape(-1, 2), m.flex_edgeflap.reshape(-1, 2)
    k = np.zeros((len(mesh.vertices), len(mesh.vertices)))
    mids = []
    for e in np.flatnonzero(flap[:, 1] != -1):
        idx = [edge[e, 0], edge[e, 1], flap[e, 0], flap[e, 1]]
        k[np.ix_(idx, idx)] += b[e, :16].reshape(4, 4)
        assert b[e, 16] == pytest.approx(0.0, abs=1e-30)  # a flat rest shape: no curved-reference term
        mids.append(mesh.vertices[idx[:2]].mean(0))
    return k, np.asarray(mids)


def _energy_density(mesh: SheetMesh, w: np.ndarray, box) -> float:
    """MuJoCo's bending energy per area [J/m^2] of the displacement ``w`` (along z), from the interior edges
    whose four vertices lie inside ``box`` (x0, x1, y0, y1), over the box's area (away from the mesh's boundary)."""
    m = sheet_spec(mesh, young=E, thickness_m=H, density=RHO, mu_table=0.0, table=False).compile()
    b = m.flex_bending.reshape(-1, 17)
    edge, flap = m.flex_edge.reshape(-1, 2), m.flex_edgeflap.reshape(-1, 2)
    x0, x1, y0, y1 = box
    u = 0.0
    for e in np.flatnonzero(flap[:, 1] != -1):
        idx = [edge[e, 0], edge[e, 1], flap[e, 0], flap[e, 1]]
        mid = mesh.vertices[idx[:2]].mean(0)
        if x0 <= mid[0] < x1 and y0 <= mid[1] < y1:
            u += 0.5 * w[idx] @ b[e, :16].reshape(4, 4) @ w[idx]
    return u / ((x1 - x0) * (y1 - y0))


def test_equilateral_element_is_a_plate_of_poisson_minus_one_third_whatever_its_poisson():
    """On a wide equilateral patch, MuJoCo's energy of ``w = (k1 x^2 + k2 y^2) / 2`` per area is
    ``D/2 (k1^2 + k2^2 + 2 nu k1 k2)`` with nu = -1/3 (the cotangent energy's continuum limit on this mesh):
    a cylinder gets the plate's ``D k^2 / 2`` exactly, a saddle 4/3 and a sphere 2/3 of a Poisson-0 plate's."""
    mesh = strip_mesh(28 * 0.0025 * np.sqrt(3) / 2, 0.06, MeshSpec(0.0025, 24, 2))  # exactly equilateral
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1] - 0.03
    dx, a = mesh.dx, 0.06 / 24  # a whole number of the lattice's periods (2 dx along x, a across), off its points
    box = ((4.25) * dx, (4.25 + 2 * 8) * dx, (4 + 0.125) * a, (4 + 0.125 + 16) * a)
    k = 2.0
    plate0 = {"cylinder x": (k, 0.0), "cylinder y": (0.0, k), "saddle": (k, -k), "sphere": (k, k)}
    for name, (k1, k2) in plate0.items():
        u = _energy_density(mesh, 0.5 * (k1 * x**2 + k2 * y**2), box)
        nu = -1.0 / 3.0
        assert u == pytest.approx(0.5 * D * (k1**2 + k2**2 + 2 * nu * k1 * k2), rel=0.01), name


def test_ribbon_bends_with_eight_ninths_of_the_plate_stiffness():
    """The ribbon (one row of triangles) has no edges along ``x`` inside it (its two side edges are boundary
    edges, which MuJoCo skips): a uniform bend's energy is 8/9 of ``D k^2 / 2`` per area, whatever the mesh size,
    and :data:`RIBBON_BENDING_FACTOR` is its inverse."""
    assert RIBBON_BENDING_FACTOR == pytest.approx(9 / 8)
    for a in (0.005, 0.0025):
        mesh = ribbon_mesh(0.1, a, 0.01)
        w = 0.5 * 3.0 * mesh.vertices[:, 0] ** 2
        u = _energy_density(mesh, w, (0.02, 0.08, 0.0, mesh.width_m))  # per area of the ribbon
        assert u == pytest.approx(8 / 9 * 0.5 * D * 9.0, rel=1e-3)


def _cantilever_tip(length: float, a: float, clamp_x: float | None = None) -> float:
    """The linear (small-deflection) tip deflection of the ribbon under its own weight, clamped (its held vertices
    fixed), from MuJoCo's bending matrix at the corrected modulus, over ``q l^4 / (8 D)``."""
    mesh = ribbon_mesh(length, a, 0.01)
    if clamp_x is not None:
        mesh.clamp_x = clamp_x
    k, _ = _stiffness(mesh, E * mesh.bending_factor)
    mass = mesh.vertex_areas() * RHO * H
    free = ~mesh.clamped
    w = np.zeros(len(mass))
    w[free] = np.linalg.solve(k[np.ix_(free, free)], -mass[free] * G)
    return float(-w[mesh.free_edge].mean() / (RHO * H * G * length**4 / (8 * D)))


@pytest.mark.parametrize("length, a", [(0.05, 0.0025), (0.05, 0.005), (0.15, 0.0025)])
def test_ribbon_cantilever_is_clamped_at_the_clamp_line(length, a):
    """Held up to ``x = a/2`` (the engine's clamp), the ribbon's small-deflection cantilever matches
    ``q l^4 / (8 D)`` with ``l`` from ``x = 0`` (measured within 0.1 %); held only up to ``x = 0``, it is clamped
    half a triangle behind, ``(1 + a / (2 l))^4`` too soft (10 % for 2.5 mm at l = 50 mm)."""
    assert _cantilever_tip(length, a) == pytest.approx(1.0, abs=0.002)
    behind = _cantilever_tip(length, a, clamp_x=0.0)
    n = round(length / a)
    assert behind == pytest.approx((1 + 0.5 * (length / n) / length) ** 4, rel=0.005)
