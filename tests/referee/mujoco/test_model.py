"""The 3D referee's scene (:func:`paperfold.referee.mujoco.model.sheet_spec`) compiled: its bodies and masses, the
sheet's flex, the table, the jaw and its constraints, the options, and a short simulation repeated bit for bit."""

import math

import mujoco
import numpy as np
import pytest

from paperfold.referee.mujoco.model import (
    RIBBON_BENDING_FACTOR,
    MeshSpec,
    modulus_from_lgb,
    ribbon_mesh,
    sheet_spec,
    strip_mesh,
)

LGB, H, RHO = 0.048, 1e-4, 800.0  # A4
E = modulus_from_lgb(LGB, H, RHO) * RIBBON_BENDING_FACTOR
TS, R = 0.0025, 5e-4


def _model(mesh, **kw):
    args = dict(young=E, thickness_m=H, density=RHO, mu_table=0.12, timestep=TS, radius_m=R,
                contact_timeconst_s=2 * TS)
    return sheet_spec(mesh, **(args | kw)).compile()


def test_bodies_joints_and_the_sheets_mass():
    """One body with three slides per vertex (and the world and the jaw); the sheet's areal weight ``rho h`` on
    the ribbon's rectangle ``(length + back) x width`` exactly, shared as a third of each triangle per vertex."""
    mesh = ribbon_mesh(0.05, 0.0025, 0.01)
    m = _model(mesh)
    n = len(mesh.vertices)
    assert m.nflex == 1 and m.flex_dim[0] == 2
    assert m.flex_vertnum[0] == n == 2 * 24 + 3  # 24 triangles' sides from x = -back to the length, each edge
    assert m.flex_elemnum[0] == len(mesh.triangles) == n - 2
    assert m.nbody == n + 2 and m.njnt == m.nv == 3 * n
    assert np.all(m.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE.value)
    vertex = m.flex_vertbodyid[:n]
    assert m.body_mass[vertex].sum() == pytest.approx(RHO * H * 0.06 * mesh.width_m, rel=1e-8)
    assert m.body_mass[vertex] == pytest.approx(RHO * H * mesh.vertex_areas(), rel=1e-8)
    assert m.body_mass[vertex].min() > 0
    # the collision radius that lifts the mid-surface off the table
    assert m.flex_radius[0] == R


def test_the_table_and_its_two_halves():
    """One plane of friction ``mu_table`` (torsion and rolling 0), the higher priority, the contact's time
    constant; with a split, two boxes meeting at ``y = friction_split_y``, their top faces at ``z = 0``."""
    mesh = ribbon_mesh(0.03)
    m = _model(mesh)
    g = m.geom("table")
    assert m.ngeom == 1 and g.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    assert g.friction == pytest.approx([0.12, 0.0, 0.0]) and g.priority[0] == 1 and g.condim[0] == 3
    assert g.solref == pytest.approx([2 * TS, 1.0])
    split = _model(mesh, friction_split_y=0.001, mu_table_right=0.3)
    left, right = split.geom("table_left"), split.geom("table_right")
    assert split.ngeom == 2 and left.type[0] == right.type[0] == mujoco.mjtGeom.mjGEOM_BOX
    assert left.friction[0] == pytest.approx(0.12) and right.friction[0] == pytest.approx(0.3)
    assert left.pos[1] + left.size[1] == pytest.approx(0.001) == right.pos[1] - right.size[1]
    assert left.pos[2] + left.size[2] == pytest.approx(0.0, abs=1e-15)
    assert _model(mesh, table=False).ngeom == 0


def test_the_jaw_holds_the_clamped_vertices_in_its_frame():
    """The jaw is a mocap body at ``jaw_pos`` (lifted by the radius) turned by ``jaw_angle`` about ``+y``; the
    sheet starts along the jaw's ``x`` axis, each clamped vertex connected to the jaw at its own origin with the
    time constant ``timestep / 50``."""
    mesh = ribbon_mesh(0.03, 0.0025, 0.005)
    a, pos = 0.3, (0.01, 0.0, 0.02)
    m = _model(mesh, jaw_pos=pos, jaw_angle=a)
    jaw = m.body("jaw")
    assert m.body_mocapid[jaw.id] == 0 and m.nmocap == 1
    assert jaw.pos == pytest.approx([0.01, 0.0, 0.02 + R], abs=1e-12)
    assert jaw.quat == pytest.approx([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0], abs=1e-9)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    v = d.flexvert_xpos
    tangent = np.array([math.cos(a), 0.0, -math.sin(a)])
    expect = np.array(pos) + np.outer(mesh.vertices[:, 0], tangent) + np.outer(mesh.vertices[:, 1], [0, 1, 0])
    assert v - [0.0, 0.0, R] == pytest.approx(expect, abs=1e-9)
    clamped = np.flatnonzero(mesh.clamped)
    assert m.neq == len(clamped) == 7  # x <= a/2: three on the bottom edge, four on the top one
    assert np.all(m.eq_type == mujoco.mjtEq.mjEQ_CONNECT.value) and np.all(m.eq_obj2id == jaw.id)
    assert list(m.eq_obj1id) == [m.body(f"v{i}").id for i in clamped]
    assert np.all(m.eq_data[:, :3] == 0.0)
    assert m.eq_solref[:, 0] == pytest.approx(TS / 50)
    assert m.eq_solimp[:, :2] == pytest.approx(0.9999)


def test_a_fixed_jaw_makes_the_clamped_vertices_static():
    mesh = strip_mesh(0.04, 0.02, MeshSpec(0.005, 4, 2))
    m = _model(mesh, jaw_fixed=True)
    clamped = mesh.clamped
    body = np.array([m.body(f"v{i}").id for i in range(len(mesh.vertices))])
    assert m.neq == 0 and m.nmocap == 0
    assert np.all(m.body_dofnum[body[clamped]] == 0) and np.all(m.body_mass[body[clamped]] == 0)
    assert np.all(m.body_dofnum[body[~clamped]] == 3)
    assert m.nv == 3 * int((~clamped).sum())


def test_the_options_and_the_layers_contact():
    m = _model(ribbon_mesh(0.03), selfcollide=True, mu_pp=0.5, selfcollide_mode="bvh", impratio=50.0, gravity=9.8)
    o = m.opt
    assert o.timestep == TS and o.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert o.solver == mujoco.mjtSolver.mjSOL_NEWTON and o.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert o.impratio == 50.0 and list(o.gravity) == [0.0, 0.0, -9.8]
    assert o.iterations == 100 and o.tolerance == 1e-10
    assert o.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE
    assert m.flex_selfcollide[0] == mujoco.mjtFlexSelf.mjFLEXSELF_BVH
    assert m.flex_friction[0] == pytest.approx([0.5, 0.0, 0.0]) and m.flex_solref[0] == pytest.approx([2 * TS, 1])
    off = _model(ribbon_mesh(0.03), mu_pp=0.5)
    assert off.flex_selfcollide[0] == mujoco.mjtFlexSelf.mjFLEXSELF_NONE and off.flex_friction[0, 0] == 0.0
    with pytest.raises(ValueError, match="self-collision mode"):
        _model(ribbon_mesh(0.03), selfcollide_mode="fast")


def test_two_builds_simulate_alike():
    """Two builds of one scene are one model: 100 steps of the sheet falling onto the table and sliding under a
    pull end in the same state, bit for bit, and the sheet has come to rest on the table."""
    mesh = ribbon_mesh(0.04)
    states = []
    for _ in range(2):
        m = _model(mesh, mu_table=0.3)
        d = mujoco.MjData(m)
        d.xfrc_applied[m.flex_vertbodyid[mesh.free_edge], 0] = 1e-4
        for _ in range(100):
            mujoco.mj_step(m, d)
        states.append((d.qpos.copy(), d.qvel.copy(), d.flexvert_xpos.copy()))
    for a, b in zip(*states):
        assert np.array_equal(a, b)
    z = states[0][2][:, 2]
    assert np.all(np.abs(z - R) < 2e-4)  # on the table within the soft contact's penetration
