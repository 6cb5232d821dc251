"""The 3D referee (paperfold.referee.mujoco) against independent solutions: the exact heavy elastica (tests/elastica.py)
for the hanging strip, and the planar engine on a frictionless lift (whose slide the planar engine gets from an
exact oracle to 0.002 mm). docs/referee3d.md gives the measured figures."""


import numpy as np
import pytest
from elastica import hanging_cantilever

from paperfold.referee.mujoco.engine import MujocoSettings, MujocoSheet, execute_mujoco
from paperfold.referee.mujoco.model import MeshSpec, modulus_from_lgb, ribbon_mesh, strip_mesh
from paperfold.units import G, gravito_bending_length

LGB = 0.048  # A4


def test_modulus_round_trips_through_lgb():
    e = modulus_from_lgb(LGB, 1e-4, 800.0)
    assert e == pytest.approx(2.08e9, rel=2e-3)  # the feasibility setting for A4
    assert gravito_bending_length(e, 1e-4, 800.0, G) == pytest.approx(LGB, rel=1e-12)


def test_strip_mesh_is_equilateral_and_weighs_the_sheet():
    m = strip_mesh(0.297, 0.01, MeshSpec(0.0025, 4))
    p = m.vertices[m.triangles]
    sides = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    inner = (m.vertices[m.triangles][:, :, 1].min(1) > 0) & (m.vertices[m.triangles][:, :, 1].max(1) < 0.01)
    ratio = sides[inner].max(1) / sides[inner].min(1)
    assert ratio.max() < 1.02  # interior triangles: equilateral to 2 %
    assert m.vertex_areas().sum() == pytest.approx((0.297 + m.dx) * 0.01, rel=1e-12)
    assert m.vertices[m.free_edge, 0] == pytest.approx(0.297)
    assert set(np.unique(m.vertices[m.clamped, 0]).round(9)) == {round(-m.dx, 9), 0.0}


def test_ribbon_mesh_is_equilateral_weighs_the_sheet_and_is_clamped_up_to_half_a_triangle():
    m = ribbon_mesh(0.297, 0.0025, 0.01)
    p = m.vertices[m.triangles]
    sides = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    x = m.vertices[:, 0]
    inner = (p[:, :, 0].min(1) > x.min() + 1e-9) & (p[:, :, 0].max(1) < 0.297 - 1e-9)
    assert (sides[inner].max(1) / sides[inner].min(1)).max() < 1 + 1e-9  # interior triangles: equilateral
    a = 0.297 / round(0.297 / 0.0025)
    assert m.width_m == pytest.approx(a * np.sqrt(3) / 2)
    assert m.vertex_areas().sum() == pytest.approx((0.297 - x.min()) * m.width_m, rel=1e-12)  # squared ends
    assert np.count_nonzero(m.free_edge) == 2 and np.all(x[m.free_edge] == pytest.approx(0.297))
    assert x[m.clamped].max() == pytest.approx(a / 2) and x[~m.clamped].min() == pytest.approx(a)
    assert set(np.unique(m.vertices[:, 1]).round(12)) == {0.0, round(m.width_m, 12)}  # nothing inside the width


def _drop_ratio(lbar: float, settings: MujocoSettings, seconds: float = 3.0) -> float:
    width = None if settings.mesh == "ribbon" else settings.across * settings.edge_m
    s = MujocoSheet(lbar * LGB, width, LGB, table=False, settings=settings)
    s.step(seconds)
    return float(-s.vertices()[s.far, 2].mean() / (lbar * LGB))


def _exact_drop(lbar: float) -> float:
    return -hanging_cantilever(lbar)[1] / lbar  # kb = 2 w: lengths in units of L_gb


@pytest.mark.parametrize("lbar", [1.04, 2.08, 3.125])
def test_hanging_strip_at_the_engine_mesh_within_3_percent(lbar):
    """The engine's mesh and timestep (a ribbon of 2.5 mm triangles, 2.5 ms, the mocap jaw): measured
    +2.1 / +0.8 / +0.3 % (docs/referee3d.md); about 0.5 s each."""
    assert _drop_ratio(lbar, MujocoSettings()) == pytest.approx(_exact_drop(lbar), rel=0.03)


@pytest.mark.parametrize("lbar", [1.04, 2.08, 3.125])
def test_hanging_strip_with_a_rigid_clamp_matches_the_elastica_within_half_a_percent(lbar):
    """Static clamped vertices (no constraint compliance): the element alone, measured within 0.1 %."""
    s = MujocoSheet(lbar * LGB, None, LGB, table=False, jaw_fixed=True)
    s.step(3.0)
    assert float(-s.vertices()[s.far, 2].mean() / (lbar * LGB)) == pytest.approx(_exact_drop(lbar), rel=0.005)


def test_the_four_across_strip_is_softer_than_the_elastica():
    """The strip mesh (four triangles across) bends across its width, which MuJoCo's element lets it do
    (docs/referee3d.md, "The shell element"): the short strip drops more than 10 % too far."""
    r = _drop_ratio(1.04, MujocoSettings(mesh="strip"), seconds=3.0)
    assert r > 1.10 * _exact_drop(1.04)


def test_hanging_strip_coarse_mesh_within_3_percent():
    """5 mm triangles at 5 ms: measured +1.2 / +0.5 / +0.1 %."""
    for lbar in (1.04, 2.08, 3.125):
        r = _drop_ratio(lbar, MujocoSettings(edge_m=0.005, timestep=0.005), seconds=2.0)
        assert r == pytest.approx(_exact_drop(lbar), rel=0.03)


def _lift_slides(settings: MujocoSettings) -> tuple[float, float]:
    from paperfold.referee.planar.execute import execute

    poses = np.array([[0.01, 0.03, 0.862828122]])  # the A4 plan's first waypoint, at rest
    ex3 = execute_mujoco(poses, 0.297, 0.297, None, LGB, mu_s=0.0, settings=settings)
    ex2 = execute(poses, 0.297, 0.297, 0.21, LGB, mu_s=0.0, mu_k=0.0)
    return ex3.sliding_m, ex2.sliding_m


@pytest.mark.slow
def test_frictionless_lift_slides_like_the_planar_engine():
    d3, d2 = _lift_slides(MujocoSettings(settle_s=3.0))
    assert d2 > 1e-3  # a real slide (1.49 mm)
    assert abs(d3 - d2) < 0.5e-3


def test_frictionless_lift_coarse_mesh():
    d3, d2 = _lift_slides(MujocoSettings(edge_m=0.005, timestep=0.005, settle_s=2.0))
    assert abs(d3 - d2) < 0.5e-3


def _drag(ratio: float, seconds: float, settings: MujocoSettings, length: float, mu: float = 0.12) -> float:
    """The mean displacement [m] along ``x`` of a flat sheet on the table pulled at its clamp line with
    ``ratio mu W`` for ``seconds`` (the jaw let go: its constraints off, the pull spread on the clamp line)."""
    s = MujocoSheet(length, None, LGB, mu=mu, settings=settings)
    s.data.eq_active[:] = 0
    s.step(0.5)
    weight = float(s.model.body_mass.sum() * G)
    line = [s.model.body(f"v{i}").id for i in np.flatnonzero(s.mesh.clamp_line)]
    x0 = s.vertices()[:, 0].mean()
    s.data.xfrc_applied[line, 0] = ratio * mu * weight / len(line)
    s.step(seconds)
    return float(s.vertices()[:, 0].mean() - x0)


def _check_friction(settings: MujocoSettings, length: float) -> None:
    assert abs(_drag(0.5, 20.0, settings, length)) < 0.2e-3  # creep at half the threshold, 20 s
    assert abs(_drag(0.9, 5.0, settings, length)) < 0.2e-3  # stays put below 0.9 mu W
    # above mu W it slides: 0.1 mu g of net acceleration against the vertices' drag would carry it ~0.1 m in 2 s
    assert _drag(1.1, 2.0, settings, length) > 0.02


@pytest.mark.slow
def test_friction_holds_below_and_slides_above_mu_w():
    _check_friction(MujocoSettings(), 0.297)


def test_friction_coarse_mesh():
    _check_friction(MujocoSettings(edge_m=0.005, timestep=0.005), 0.1)


def test_more_friction_under_the_right_half_spins_the_sheet_to_the_right():
    """A 6 cm square (the full-width strip mesh, 1 cm triangles) pushed forward by the jaw, with the table's
    friction 0.05 / 0.3 under its left / right half and the mirror: the half with more friction slides less, so
    its side edge folds longer, ``fold_right > fold_left`` and the spin ``atan((fold_left - fold_right) / w)``
    is more negative than the mirror's (measured -0.73 against +0.73 deg). The mesh is symmetric about its
    midline, so the mirror's spin is the opposite one (the unperturbed sheet's is 0.000 deg)."""
    st = MujocoSettings(mesh="strip", edge_m=0.01, across=6, timestep=0.005, settle_s=0.5, speed_m_s=0.04,
                        turn_rad_s=0.5)
    poses = np.array([[0.01, 0.02, 1.2], [0.04, 0.02, 2.6]])
    right = execute_mujoco(poses, 0.06, 0.06, 0.06, LGB, mu_s=0.05, mu_right=0.3, settings=st)
    left = execute_mujoco(poses, 0.06, 0.06, 0.06, LGB, mu_s=0.3, mu_right=0.05, settings=st)
    assert right.status == left.status == "completed"
    assert (right.sliding_right_m - right.sliding_left_m) < (left.sliding_right_m - left.sliding_left_m) - 2e-3
    assert right.spin_error_deg < left.spin_error_deg - 0.5
    assert right.spin_error_deg == pytest.approx(-left.spin_error_deg, abs=1e-3)


def test_the_sheet_rests_on_the_table_not_in_it():
    """The table's contacts are stiff (time constant two timesteps): the settled sheet's mid-surface sinks less
    than 0.05 mm into the table (measured 0.026 mm at the engine's settings; MuJoCo's default 0.02 s sinks it
    0.34 mm, which moved the frictionless lift's slide by 0.16 mm and the A4 plans' sliding by about 2.5 mm)."""
    s = MujocoSheet(0.1, None, LGB, mu=0.0)
    s.step(1.0)
    z = s.vertices()[~s.mesh.clamped, 2]
    assert -0.05e-3 < z.mean() < 0.0


def test_the_side_view_of_a_3d_execution_animates(tmp_path):
    """The ribbon's side edge per waypoint, drawn by the planar engine's animation (matplotlib, headless)."""
    from PIL import Image

    from paperfold.figures.experiments import write_animation

    poses = np.array([[0.005, 0.01, 0.4], [0.01, 0.03, 0.863]])
    ex = execute_mujoco(poses, 0.1, 0.1, None, LGB, settings=MujocoSettings(edge_m=0.005, timestep=0.005,
                                                                           settle_s=0.2), keep_frames=True)
    fr = ex.side_frames("nfm_open")
    assert len(fr.shapes_m) == 3 and fr.shapes_m[0].shape[1] == 2
    assert fr.shapes_m[0][0, 0] == pytest.approx(0.1, abs=1e-3) and fr.shapes_m[-1][-1, 1] == pytest.approx(0.03, abs=1e-3)
    n = write_animation(fr, tmp_path / "a.gif")
    assert n == 3 and Image.open(tmp_path / "a.gif").n_frames == 3


def test_square_mesh_is_the_true_square_gripped_at_a_corner():
    from paperfold.referee.mujoco.model import square_mesh

    side, corner = 0.26, 0.02
    m = square_mesh(side, 0.01, corner)
    x, y = m.vertices[:, 0], m.vertices[:, 1]
    assert m.vertex_areas().sum() == pytest.approx(side**2, rel=1e-12)  # the whole square, nothing behind the jaw
    assert x.min() == pytest.approx(-corner) and x.max() == pytest.approx(side * np.sqrt(2) - corner)
    assert np.abs(y).max() == pytest.approx(side / np.sqrt(2))
    assert np.all(np.abs(y) <= np.minimum(x + corner, side * np.sqrt(2) - corner - x) + 1e-12)  # inside the diamond
    held = m.vertices[m.clamped]
    assert np.all(held[:, 0] <= 1e-12) and len(held) >= 3  # the corner's triangle: a jaw of finite width
    assert np.ptp(held[:, 1]) > 0.02  # 2 corner at the clamp line, less one triangle
    assert m.free_edge.sum() == 1  # the far corner
    p = m.vertices[m.triangles]
    sides = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)
    assert np.median(sides.max(1) / sides.min(1)) < 1.02  # equilateral, turned by 45 degrees
