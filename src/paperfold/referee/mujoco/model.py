"""The MuJoCo model of the sheet on the table: an equilateral-triangle flex shell, the jaw, the table, built as
data with :class:`mujoco.MjSpec` (:func:`sheet_spec`).

The sheet is a 2D flex (``dim=2``) of triangles, one body with three slide joints per free vertex (what
``flexcomp`` builds, added body by body so that the clamped vertices can belong to the jaw). Its shell elasticity
is MuJoCo's bending and stretching model (``elastic2d`` "both") with Young's modulus derived from the paper's
``L_gb`` and thickness, ``E = 24 rho g L_gb^3 / h^2`` (``L_gb = (E h^2 / (24 rho g))^(1/3)``), Poisson 0 (the
planar rod's inextensible, width-free bending). Each vertex carries a third of its triangles' mass, so the
areal weight ``rho g h`` is exact on the mesh. See docs/referee3d.md for the settings and why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from paperfold.units import G

if TYPE_CHECKING:
    import mujoco

__all__ = ["RIBBON_BENDING_FACTOR", "MeshSpec", "SheetMesh", "modulus_from_lgb", "ribbon_mesh", "ribbon_width",
           "sheet_spec", "square_mesh", "strip_mesh"]

#: The ribbon's bending correction (docs/referee3d.md, "The shell element"): MuJoCo's flex bending (the
#: cotangent energy of Wardetzky et al. with the stiffness ``3 mu h^3 / (24 A_e)``, ``mu = E / (2 (1 + nu))``,
#: ``ComputeBending`` in ``src/user/user_mesh.cc``) sums over interior edges only (``mj_flexPassiveBend`` skips
#: the boundary ones). On an equilateral mesh an edge of direction ``t`` and normal ``n`` measures
#: ``w_tt - 3 w_nn``; a bend of curvature ``k`` along ``x`` gives ``(k - 0)^2`` to the edges along ``x`` and
#: ``(k/4 - 9k/4)^2 = 4 k^2`` to each of the two diagonal directions: the edges along ``x`` carry 1/9 of it. The
#: ribbon's edges along ``x`` are its two side edges, boundary edges, so its bending stiffness is ``8/9 E h^3/12``
#: exactly; the ribbon's modulus is ``9/8`` times the sheet's (tests/referee/mujoco/test_element.py measures both).
RIBBON_BENDING_FACTOR = 9.0 / 8.0


def modulus_from_lgb(lgb_m: float, thickness_m: float, density: float, g: float = G) -> float:
    """Young's modulus [Pa] of a sheet of gravito-bending length ``lgb_m``: ``E = 24 rho g L_gb^3 / h^2``."""
    if not (lgb_m > 0 and thickness_m > 0 and density > 0):
        raise ValueError(f"L_gb, thickness and density must be positive, got {lgb_m!r}, {thickness_m!r}, {density!r}")
    return 24.0 * density * g * lgb_m**3 / thickness_m**2


@dataclass(frozen=True)
class MeshSpec:
    """How to mesh a sheet: the triangle's side ``edge_m`` (the target; the columns are fitted to the length)
    and the number of triangle rows across the strip's width ``across``."""

    edge_m: float = 0.0025
    across: int = 4
    clamped_columns: int = 2
    #: put the last clamped column at ``x = dx/2`` (not at ``x = 0``): the element's clamp is then at ``x = 0``
    hinge_clamp: bool = False


@dataclass
class SheetMesh:
    """Vertices ``(n, 3)`` [m] in the sheet's rest frame (x along the sheet from the clamp line, y across,
    z = 0), triangles ``(m, 3)``, the column of each vertex, the column spacing ``dx`` [m], the number of
    clamped columns (the edge column at ``x = -dx`` and the clamp line at ``x = 0``) and the width [m]."""

    vertices: np.ndarray
    triangles: np.ndarray
    column: np.ndarray
    dx: float
    clamped_columns: int
    width_m: float
    #: for the ribbon: the vertices held by the jaw are those with ``x <= clamp_x`` (None: by column)
    clamp_x: float | None = None
    #: the factor on Young's modulus that gives the mesh the sheet's bending stiffness (1: none)
    bending_factor: float = 1.0

    @property
    def clamped(self) -> np.ndarray:
        if self.clamp_x is not None:
            return self.vertices[:, 0] <= self.clamp_x + 1e-12
        return self.column < self.clamped_columns

    @property
    def clamp_line(self) -> np.ndarray:
        """The clamped vertices nearest the free edge (where a pull on the sheet is applied)."""
        if self.clamp_x is not None:
            x = self.vertices[:, 0]
            return self.clamped & (x >= -1e-12)
        return self.column == self.clamped_columns - 1

    @property
    def free_edge(self) -> np.ndarray:
        """Vertices of the far edge (the last column; the ribbon's two at ``x = length``)."""
        if self.clamp_x is not None:
            x = self.vertices[:, 0]
            return x >= x.max() - 1e-12
        return self.column == self.column.max()

    def vertex_areas(self) -> np.ndarray:
        """Each vertex's share (a third of each of its triangles) of the sheet's area [m^2]."""
        p = self.vertices[self.triangles]
        a = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        out = np.zeros(len(self.vertices))
        np.add.at(out, self.triangles.ravel(), np.repeat(a / 3.0, 3))
        return out


def strip_mesh(length_m: float, width_m: float, spec: MeshSpec = MeshSpec()) -> SheetMesh:
    """A strip of (nearly) equilateral triangles: columns of vertices across the width every
    ``dx = edge sqrt(3)/2`` along ``x`` (fitted so that a whole number of columns spans ``length_m`` from the
    clamp line), every other column shifted by half a triangle, the shifted columns' outer vertices on the
    side edges. ``clamped_columns - 1`` extra columns behind ``x = 0`` are the sheet inside the jaw, held with the
    clamp line ``x = 0``: the free length from the clamp line is ``length_m`` exactly, as the planar rod's ghost
    edge. The triangles' side across is ``width / across``;
    the mesh is equilateral where that equals ``edge_m``, and symmetric about ``y = width / 2``.

    Each column's edges across are the hinges of a bend along ``x`` (docs/referee3d.md, "The shell element"), each
    bending the cell half a column either side of it: held up to the column at ``x = 0``, the element is clamped
    half a column behind the clamp line. With ``spec.hinge_clamp`` the columns sit at ``x = dx/2 + k dx``
    (``dx = length / (nx + 1/2)``, the last one at ``length_m``) and the last clamped column at ``x = dx/2``, so
    that the element's clamp is at ``x = 0``, as the ribbon's (:func:`ribbon_mesh`)."""
    if not (length_m > 0 and width_m > 0 and spec.edge_m > 0 and spec.across >= 1):
        raise ValueError(f"bad sheet or mesh: length {length_m!r}, width {width_m!r}, {spec!r}")
    nx = max(2, int(round(length_m / (spec.edge_m * math.sqrt(3) / 2))))
    dx = length_m / (nx + 0.5) if spec.hinge_clamp else length_m / nx
    shift = 0.5 * dx if spec.hinge_clamp else 0.0
    ny = int(spec.across)
    ay = width_m / ny
    verts, cols, index = [], [], {}
    nc = int(spec.clamped_columns)
    for c in range(nx + nc):  # columns 0 .. nc - 1 in the jaw (nc - 1 the clamp line at x = 0), the last the free edge
        x = (c - nc + 1) * dx + shift
        if (c - nc) % 2 == 0:
            ys = [k * ay for k in range(ny + 1)]
            keys = [2 * k for k in range(ny + 1)]
        else:
            ys = [0.0] + [(k + 0.5) * ay for k in range(ny)] + [width_m]
            keys = [0] + [2 * k + 1 for k in range(ny)] + [2 * ny]
        for y, k in zip(ys, keys):
            index[(c, k)] = len(verts)
            verts.append((x, y, 0.0))
            cols.append(c)
    tris = []
    for c in range(nx + nc - 1):
        a, b = (c, c + 1)
        ka = sorted(k for (cc, k) in index if cc == a)
        kb = sorted(k for (cc, k) in index if cc == b)
        # merge the two columns' vertices by y (key) and fan triangles between them; where both columns' next
        # vertex is the side edge's (a tie at y = w), the column behind advances first, so that the last quad is
        # split as the mirror image of the first one: the mesh is symmetric about y = w/2
        i = j = 0
        while i < len(ka) - 1 or j < len(kb) - 1:
            if j >= len(kb) - 1 or (i < len(ka) - 1 and (ka[i + 1] < kb[j + 1]
                                                         or (ka[i + 1] == kb[j + 1] and ka[i] <= kb[j]))):
                tris.append((index[(a, ka[i])], index[(a, ka[i + 1])], index[(b, kb[j])]))
                i += 1
            else:
                tris.append((index[(a, ka[i])], index[(b, kb[j + 1])], index[(b, kb[j])]))
                j += 1
    v = np.asarray(verts, dtype=float)
    t = np.asarray(tris, dtype=int)
    # orient every triangle counter-clockwise seen from +z (the shell's normal up)
    p = v[t]
    flip = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    return SheetMesh(v, t, np.asarray(cols), dx, nc, width_m)


def ribbon_width(edge_m: float) -> float:
    """The width [m] of the ribbon of triangles of side ``edge_m``: their height ``edge_m sqrt(3) / 2``."""
    return float(edge_m) * math.sqrt(3.0) / 2.0


def ribbon_mesh(length_m: float, edge_m: float = 0.0025, back_m: float = 0.01) -> SheetMesh:
    """One row of equilateral triangles between two side edges ``y = 0`` and ``y = edge sqrt(3)/2``: the
    referee of a rectangle, whose width cancels (docs/referee3d.md, "The shell element").

    The bottom edge has vertices every ``a`` (``edge_m`` fitted so that a whole number spans ``length_m``) from
    ``x = -back_m`` (rounded up to a whole ``a``) to ``x = length_m``, the top edge halfway between them; both ends
    are squared (a top vertex at the back end and at ``x = length_m``), so the free edge is the two vertices at
    ``x = length_m``. With only two vertices across, the mesh has no curvature across its width: it bends as
    the planar rod does (the strip of :func:`strip_mesh` also curves across, which MuJoCo's element lets it do
    at a cost, a spurious softening). The jaw holds every vertex with ``x <= a / 2``: the bottom vertex at
    ``x = 0`` and the top one at ``a / 2``, the last clamped pair, whose hinge (their edge) bends the cell
    ``[0, a/2]``: the element's clamp is then at ``x = 0``, so the free length is ``length_m`` (the test
    ``test_ribbon_cantilever_is_clamped_at_the_clamp_line`` measures it; holding ``x <= 0`` instead clamps it at
    ``x = -a/2``). Its bending factor is :data:`RIBBON_BENDING_FACTOR`."""
    if not (length_m > 0 and edge_m > 0 and back_m >= 0):
        raise ValueError(f"bad ribbon: length {length_m!r}, edge {edge_m!r}, back {back_m!r}")
    n = max(2, int(round(length_m / edge_m)))
    a = length_m / n
    w = ribbon_width(a)
    jb = max(1, int(math.ceil(back_m / a - 1e-9)))
    bottom = [k * a for k in range(-jb, n + 1)]
    top = [-jb * a] + [(k + 0.5) * a for k in range(-jb, n)] + [length_m]
    pts = sorted([(x, 0.0) for x in bottom] + [(x, w) for x in top], key=lambda p: (round(p[0], 12), p[1]))
    v = np.array([(x, y, 0.0) for x, y in pts])
    bi = [i for i, p in enumerate(pts) if p[1] == 0.0]
    ti = [i for i, p in enumerate(pts) if p[1] != 0.0]
    tris, i, j = [], 0, 0
    while i < len(bi) - 1 or j < len(ti) - 1:
        if j >= len(ti) - 1 or (i < len(bi) - 1 and v[bi[i + 1], 0] <= v[ti[j + 1], 0]):
            tris.append((bi[i], bi[i + 1], ti[j]))
            i += 1
        else:
            tris.append((bi[i], ti[j + 1], ti[j]))
            j += 1
    t = np.asarray(tris, dtype=int)
    p = v[t]
    flip = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] < 0
    t[flip] = t[flip][:, [0, 2, 1]]
    column = np.arange(len(v))  # the vertices in order along x
    return SheetMesh(v, t, column, a / 2, 0, w, clamp_x=0.5 * a, bending_factor=RIBBON_BENDING_FACTOR)


#: MuJoCo's ``elastic2d`` keyword "both" (``none``, ``bend``, ``stretch``, ``both``: 0 to 3): the shell's bending and
#: stretching
_ELASTIC2D_BOTH = 3


def _g(x: float) -> float:
    """``x`` rounded to 9 significant digits (``%.9g``): the precision of the scene's numbers."""
    return float(f"{float(x):.9g}")


def sheet_spec(mesh: SheetMesh, *, young: float, thickness_m: float, density: float, mu_table: float,
               jaw_pos: tuple[float, float, float] = (0.0, 0.0, 0.0), jaw_angle: float = 0.0,
               timestep: float = 0.005, damping_s: float = 0.02, radius_m: float = 5e-4, impratio: float = 100.0,
               jaw_fixed: bool = False, table: bool = True, gravity: float = G,
               friction_split_y: float | None = None, mu_table_right: float | None = None,
               selfcollide: bool = False, mu_pp: float = 0.0, contact_timeconst_s: float = 0.02,
               selfcollide_mode: str = "auto") -> mujoco.MjSpec:
    """The :class:`mujoco.MjSpec` of the sheet clamped in the jaw above the table (module docstring); its
    ``compile()`` is the model.

    Every vertex is a body with three slide joints; the sheet starts in the jaw's frame at ``jaw_pos`` rotated by
    ``jaw_angle`` about ``+y`` (the sheet's tangent at the clamp line is ``(cos a, 0, -sin a)``). The jaw is a
    rigid mocap body the engine moves (:class:`~paperfold.referee.mujoco.engine.MujocoSheet`); each clamped vertex is
    held to it by a ``connect`` equality (time constant ``timestep / 50``, ``refsafe`` off, impedance 0.9999).
    MuJoCo 4.1 refuses flex elasticity on vertices that belong to a mocap body, and on vertices of one body with
    joints (a jaw body with two slides and a hinge, the clamped vertices on it) the shell's forces reach the free
    vertices wrongly (the first free column falls through the table), hence the constraints.
    ``jaw_fixed`` makes the clamped vertices static bodies (a clamp that never moves). The sheet's collision
    radius ``radius_m`` lifts its mid-surface that far above the table: the sheet's initial height.
    ``mu_table`` is the table's friction (the sheet's own is 0, MuJoCo takes the larger of the two); with
    ``friction_split_y`` the table is two half-planes, ``y`` below it at ``mu_table`` and above it at
    ``mu_table_right`` (the two halves' frictions). ``selfcollide`` turns on the flex's self-collision (MuJoCo's
    ``selfcollide``, mode ``selfcollide_mode``: the sheet's layers touch), with friction ``mu_pp`` between them;
    the table's geoms have the higher contact ``priority``, so a sheet-table contact takes the table's friction,
    not the larger of the two. ``contact_timeconst_s`` is the time constant (``solref``) of the table's contacts
    and of the layers' contacts on each other: MuJoCo's default 0.02 s lets the sheet sink into the table by
    about 0.34 mm under its weight (a penetration that scales with its square), and lets a layer falling onto
    another pass through it (docs/referee3d.md, "Self-contact").

    Every real number is rounded to 9 significant digits (:func:`_g`), as an MJCF file of the scene written with
    ``%.9g`` carries it: the two compile to the same model, bit for bit."""
    import mujoco

    if selfcollide_mode not in ("auto", "narrow", "bvh", "sap"):
        raise ValueError(f"unknown self-collision mode {selfcollide_mode!r} (auto, narrow, bvh or sap)")
    selfmode = selfcollide_mode if selfcollide else "none"
    areas = mesh.vertex_areas()
    mass = areas * density * thickness_m
    ca, sa = math.cos(jaw_angle), math.sin(jaw_angle)
    jx, jy, jz = jaw_pos
    contact_solref = [_g(contact_timeconst_s), 1.0]
    clamped = mesh.clamped

    spec = mujoco.MjSpec()
    spec.modelname = "sheet"
    spec.compiler.autolimits = True
    opt = spec.option
    opt.timestep = _g(timestep)
    opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = _g(impratio)
    opt.gravity = [0.0, 0.0, _g(-gravity)]
    opt.iterations = 100
    opt.tolerance = 1e-10
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_REFSAFE

    world = spec.worldbody
    if table:
        if friction_split_y is None:
            world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[2.0, 2.0, 0.01],
                           friction=[_g(mu_table), 0.0, 0.0], condim=3, priority=1, solref=contact_solref)
        else:
            right = mu_table if mu_table_right is None else mu_table_right
            for name, y, mu in (("table_left", friction_split_y - 1, mu_table),
                                ("table_right", friction_split_y + 1, right)):
                world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[2.0, 1.0, 0.01],
                               pos=[0.0, _g(y), -0.01], friction=[_g(mu), 0.0, 0.0], condim=3, priority=1,
                               solref=contact_solref)
    if not jaw_fixed:
        quat = (math.cos(jaw_angle / 2), 0.0, math.sin(jaw_angle / 2), 0.0)
        world.add_body(name="jaw", mocap=True, pos=[_g(jx), _g(jy), _g(jz + radius_m)], quat=[_g(q) for q in quat])
    names = []
    for i, (p, m) in enumerate(zip(mesh.vertices, mass)):
        # the vertex's world position: the jaw's frame applied to its rest position
        wx, wz = jx + ca * p[0] + sa * p[2], jz - sa * p[0] + ca * p[2]
        pos = [_g(wx), _g(jy + p[1]), _g(wz + radius_m)]
        names.append(f"v{i}")
        if clamped[i] and jaw_fixed:  # held by a fixed clamp: a static body
            world.add_body(name=f"v{i}", pos=pos)
            continue
        body = world.add_body(name=f"v{i}", pos=pos, explicitinertial=True, ipos=[0.0, 0.0, 0.0], mass=_g(m),
                              inertia=[1e-12, 1e-12, 1e-12])
        for axis in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]):
            body.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    if not jaw_fixed:
        for i in np.flatnonzero(clamped):
            eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY, name1=f"v{i}",
                                   name2="jaw", solref=[_g(0.02 * timestep), 1.0],
                                   solimp=[0.9999, 0.9999, 0.001, 0.5, 2.0])
            eq.data[:3] = 0.0  # the anchor: the vertex's origin
    spec.add_flex(name="sheet", dim=2, radius=_g(radius_m), vertbody=names,
                  elem=[int(k) for k in np.ravel(mesh.triangles)], condim=3,
                  friction=[_g(mu_pp if selfcollide else 0.0), 0.0, 0.0],
                  selfcollide=getattr(mujoco.mjtFlexSelf, f"mjFLEXSELF_{selfmode.upper()}"), solref=contact_solref,
                  young=_g(young), poisson=0.0, thickness=_g(thickness_m), damping=_g(damping_s),
                  elastic2d=_ELASTIC2D_BOTH)
    return spec


def square_mesh(side_m: float, edge_m: float = 0.01, corner_m: float = 0.02) -> SheetMesh:
    """The diagonal fold's true square of side ``side_m`` gripped at a corner (docs/referee3d.md, "The diagonal
    fold"): the equilateral strip of :func:`strip_mesh` over the square (triangles of side ``edge_m``, their rows
    along one side), turned by 45 degrees so that its diagonal runs along ``x``, the gripped corner at
    ``x = -corner_m`` and the far corner at ``x = side sqrt(2) - corner_m``. The jaw holds every vertex with
    ``x <= 0``: the corner's triangle ``corner_m`` deep and ``2 corner_m`` wide at the clamp line ``x = 0`` (a
    jaw of finite width). MuJoCo's element bends an equilateral mesh as an isotropic plate of Poisson -1/3
    whatever its orientation, so the turn changes nothing of its stiffness (bending factor 1)."""
    if not (side_m > 0 and edge_m > 0 and 0 < corner_m < 0.5 * side_m * math.sqrt(2.0)):
        raise ValueError(f"bad square: side {side_m!r}, edge {edge_m!r}, corner {corner_m!r}")
    base = strip_mesh(side_m, side_m, MeshSpec(edge_m, max(1, int(round(side_m / edge_m))), 1))
    u, v = base.vertices[:, 0], base.vertices[:, 1]
    r = 1.0 / math.sqrt(2.0)
    verts = np.column_stack([r * (u + v) - corner_m, r * (v - u), np.zeros_like(u)])
    return SheetMesh(verts, base.triangles.copy(), base.column.copy(), 0.5 * edge_m, 0, side_m, clamp_x=0.0)
