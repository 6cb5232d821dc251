# paperfold experiment configuration. The one model of it, with every default, bound and unit, is
# src/paperfold/config.py (the schema workflow/schemas/config.schema.yaml is generated from it); a key left out
# takes its default there. Lengths in metres. Add a paper by its L_gb (from `paperfold measure-lgb`) and its size.

papers:
  A4: {length: 0.297, width: 0.210, lgb: 0.048}
  US: {length: 0.2794, width: 0.2159, lgb: 0.060}
  # cardboard, US Letter size. The common start (0.01, 0.03) m lies in its l_s penalty region (l_s_bar = 0.58 <
  # 0.958 at L_gb = 0.132 m); planning.snap_start moves it to the nearest valid cell of the trained network
  # at run time (logged, and recorded in the trajectory's sidecar as start_snapped)
  CB: {length: 0.2794, width: 0.2159, lgb: 0.132}
  # square origami paper folded along its diagonal; `length` is the diagonal of a 26 cm square
  OR: {length: 0.3677, width: 0.3677, lgb: 0.043, penalty_ls_bar: 1.137}

# planar DER resolution for the simulations
rod:
  n_edges: 100

# hanging-test calibration curve eps(lbar) (results/calibration/lgb_curve.parquet)
calibration:
  n_edges: 400
  lbar_min: 0.1
  lbar_max: 10.0
  n_points: 100

# the paper the force-manifold simulation stands for (the dimensional columns of the dataset are at its
# L_gb; the paper trained at L_gb = 0.0365 m). Its thickness sets the stretching stiffness
# k_s / (rho g A L_gb) = 24 (L_gb / h)^2; everything else is nondimensional.
simulation:
  lgb: 0.0365
  thickness: 1.0e-4
  density: 800.0
  width: 0.21

# force-manifold samples (DESIGN.md section 2): one family of equilibria per suspended length on the
# grid ls_min:ls_step:ls_max, traced with spacing `step` in the (x_bar, z_bar) plane; DER edges of about
# `dl` (at least `min_edges`). Shards are contiguous blocks of the grid.
# The `paper` profile (profiles/paper.yaml) makes >= 95,796 samples.
sampling:
  ls_min: 0.3
  ls_max: 6.84
  ls_step: 0.05
  step: 0.06
  dl: 0.0125
  min_edges: 80
  n_shards: 8

# held-out DER families for the network's accuracy (results/dataset/holdout.parquet): l_s half-way between
# the training grid's, every `holdout_every`-th
evaluation:
  holdout_every: 4

# neural force manifold training (paper Sec. IV-B; src/paperfold/nfm/train.py): 4 x 392 ReLU, MAE loss,
# 80/20 split, batch 128 doubling to 4096 at each switch back to Adam, Adam <-> SGD when the validation
# error stalls for `patience` epochs, then `final_epochs` on the whole dataset. Seeded, deterministic on CPU.
training:
  seed: 0
  epochs: 250
  final_epochs: 50
  patience: 10
  threads: 2

# planning over the neural force manifold (DESIGN.md section 4, src/paperfold/planning/): cells of
# delta_m [m] (delta_bar = delta_m / the paper's L_gb), start (x, z) [m], goal (C - goal_offset_m[0],
# goal_offset_m[1]) [m], a smoothed path of n_points; the network is tabulated once on a grid of
# grid_spacing_bar (results/model/manifold_grid.npz) and read bilinearly per cell. mu_s: the table's static
# friction, for the share of the path that asks for more. A paper may set its own `start_m`.
planning:
  delta_m: 0.002
  start_m: [0.01, 0.03]
  goal_offset_m: [0.01, 0.03]
  n_points: 240
  mu_s: 0.12
  grid_spacing_bar: 0.01
  search: dijkstra
  height_penalty: {z_min_m: 0.0, weight: 0.0}   # off; e.g. {z_min_m: 0.01, weight: 1.0} keeps off the table
  snap_start: true   # a start outside W or in the penalty region: plan from the nearest valid cell (logged)
  # the trajectories `rule all` builds ({paper}_{crease}: crease `half` or C in metres)
  scenarios: [A4_0.25, A4_half, US_0.20, US_half, CB_0.20, CB_half, OR_0.30]

# where the paper frame (origin at the initial grip, x towards the crease, z up) sits in the robot's base
# frame: p_base = R p_paper + base_position, R from extrinsic Euler angles [deg]
robot:
  base_position: [0.45, 0.0, 0.0]
  base_rotation_deg: [0.0, 0.0, 0.0]
  euler_order: xyz
