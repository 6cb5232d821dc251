"""The 3D referee's self-contact (MuJoCo's flex self-collision, docs/referee3d.md "Self-contact"), in isolation:
two layers of the A4 ribbon, the lower one held still, the upper one dropped, pressed and pulled onto it.

The gap between the layers is their mid-surfaces' distance less the contact distance ``2 r`` (the collision radius
``r`` on each layer). Its tolerance is the paper's thickness ``h`` = 0.1 mm: a penetration below the sheet's own
thickness, a tenth of the 1 mm the upper layer would have to sink to cross the lower one. The soft contact's
penetration at rest is proportional to the load (times the square of the contact's time constant): 0.007 mm under
the layer's own weight, 0.07 mm under 11 times it."""

import numpy as np

from paperfold.referee.mujoco.engine import MujocoSettings
from paperfold.referee.mujoco.model import RIBBON_BENDING_FACTOR, SheetMesh, modulus_from_lgb, ribbon_mesh, sheet_spec
from paperfold.units import G

LGB, H, RHO = 0.048, 1e-4, 800.0  # A4
TOL = H


def _stack(drop_m=0.002, press=0.0, pull=0.0, seconds=1.0, timeconst_s=None, mu_pp=0.5):
    """Two 10 cm layers of the engine's ribbon, the lower one static on the table, the upper one released
    ``drop_m`` above contact and pressed by ``press`` times its weight. After a quarter of ``seconds`` it is pulled
    along ``x`` by ``pull mu_pp`` times its normal load. Returns the gaps at the end and their least value over the
    run [m], the upper layer's slide from the pull's start [m] and the number of layer-on-layer contacts."""
    import mujoco

    s = MujocoSettings()
    r, ts = s.radius_m, s.timestep
    base = ribbon_mesh(0.1, s.edge_m, 0.0)
    n = len(base.vertices)
    v = np.vstack([base.vertices, base.vertices + (0.0, 0.0, 2 * r + drop_m)])
    t = np.vstack([base.triangles, base.triangles + n])
    col = np.r_[np.zeros(n, int), np.ones(n, int)]  # column 0 (the lower layer) is held: static bodies
    mesh = SheetMesh(v, t, col, base.dx, 1, base.width_m)
    m = sheet_spec(mesh, young=modulus_from_lgb(LGB, H, RHO) * RIBBON_BENDING_FACTOR, thickness_m=H, density=RHO,
                   mu_table=1.0, jaw_fixed=True, timestep=ts, radius_m=r, impratio=s.impratio, selfcollide=True,
                   mu_pp=mu_pp, contact_timeconst_s=2 * ts if timeconst_s is None else timeconst_s).compile()
    d = mujoco.MjData(m)
    top = [m.body(f"v{i}").id for i in range(n, 2 * n)]
    w = m.body_mass[top] * G
    d.xfrc_applied[top, 2] = -press * w
    steps = int(round(seconds / ts))
    least, x0 = np.inf, None
    for k in range(steps):
        if k == steps // 4:
            d.xfrc_applied[top, 0] = pull * mu_pp * (1.0 + press) * w
            x0 = float(np.mean(d.flexvert_xpos[n:, 0]))
        mujoco.mj_step(m, d)
        p = d.flexvert_xpos
        least = min(least, float(np.min(p[n:, 2] - p[:n, 2])) - 2 * r)
    p = np.array(d.flexvert_xpos)
    gaps = p[n:, 2] - p[:n, 2] - 2 * r
    contacts = sum(1 for c in d.contact[:d.ncon] if c.flex[0] >= 0 and c.flex[1] >= 0)
    return gaps, least, float(p[n:, 0].mean()) - x0, contacts


def test_a_layer_dropped_onto_another_rests_on_it():
    gaps, least, _, contacts = _stack(drop_m=0.002)
    assert contacts > 0
    assert gaps.min() >= -TOL  # -0.007 mm measured
    assert gaps.max() < TOL  # and it does rest on it (no bounce, no float)
    assert least > -2 * MujocoSettings().radius_m  # during the impact it never crosses (-0.44 mm at worst)


def test_a_layer_pressed_onto_another_stays_above_it():
    gaps, _, _, _ = _stack(drop_m=0.0005, press=10.0)
    assert gaps.min() >= -TOL  # -0.07 mm under 11 times the layer's weight


def test_with_mujocos_default_contact_time_constant_the_layers_pass_through():
    """What the engine's contact time constant (two timesteps) is for: MuJoCo's default 0.02 s lets the upper
    layer sink through the lower one (-1.8 mm)."""
    gaps, _, _, _ = _stack(drop_m=0.002, timeconst_s=0.02)
    assert gaps.min() < -2 * MujocoSettings().radius_m


def test_paper_on_paper_friction_holds_a_stacked_layer_below_its_threshold():
    _, _, slide, _ = _stack(pull=0.9, seconds=1.5)
    assert abs(slide) < 0.05e-3  # 0.9 mu_pp: 0.002 mm in 1.1 s (0.033 mm in 20 s; 0.5 mu_pp: 0.004 mm in 3 s)


def test_paper_on_paper_friction_lets_a_stacked_layer_slide_above_its_threshold():
    _, _, slide, _ = _stack(pull=1.1, seconds=1.5)
    assert slide > 2e-3  # 4.9 mm in 1.1 s
