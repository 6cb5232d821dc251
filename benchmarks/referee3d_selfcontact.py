"""MuJoCo flex self-collision in isolation (docs/referee3d.md, "Self-contact"): a ribbon folded at rest (two layers
joined by a half-circle crease), its top layer 8 mm above the bottom one, soft (E = 2e6 Pa) so that it falls under
gravity onto the bottom layer; self-collision off and on.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/referee3d_selfcontact.py
"""
import mujoco
import numpy as np

from paperfold.referee.mujoco.model import SheetMesh, ribbon_mesh, sheet_spec

L = 0.1; mesh = ribbon_mesh(L, 0.005, 0.005)
x = mesh.vertices[:, 0].copy()
# fold about x = L/2 with a half circle of radius r: x > L/2 - ... map arc length to a U (top layer above)
r = 0.004; s0 = 0.06; arc = np.pi * r
v = mesh.vertices.copy()
for i, xi in enumerate(x):
    if xi <= s0:
        v[i, 0], v[i, 2] = xi, 0.0
    elif xi <= s0 + arc:
        th = (xi - s0) / r
        v[i, 0], v[i, 2] = s0 + r * np.sin(th), r * (1 - np.cos(th))
    else:
        v[i, 0], v[i, 2] = s0 - (xi - s0 - arc), 2 * r
m2 = SheetMesh(v, mesh.triangles, mesh.column, mesh.dx, 0, mesh.width_m, clamp_x=-1.0)  # nothing clamped
for sc in (False, True):
    m = sheet_spec(m2, young=2e6, thickness_m=1e-4, density=800, mu_table=0.5, jaw_fixed=True, timestep=0.0025,
                   selfcollide=sc, mu_pp=0.4, contact_timeconst_s=0.005).compile()
    d = mujoco.MjData(m)
    for _ in range(800):
        mujoco.mj_step(m, d)
    p = np.array(d.flexvert_xpos); top = x > s0 + arc + 0.01
    nff = sum(1 for c in d.contact[:d.ncon] if c.flex[0] >= 0 and c.flex[1] >= 0)
    print("selfcollide", sc, "top layer z (mm) min %.3f mean %.3f; bottom mean %.3f; flex-flex contacts %d" % (
        1e3 * p[top, 2].min(), 1e3 * p[top, 2].mean(), 1e3 * p[x < s0 - 0.01, 2].mean(), nff))
