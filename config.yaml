# paperfold experiment configuration; validated against workflow/schemas/config.schema.yaml.
# Lengths in metres. Add a paper by its L_gb (from `paperfold measure-lgb`) and its size.

papers:
  A4: {length: 0.297, width: 0.210, lgb: 0.048}
  US: {length: 0.2794, width: 0.2159, lgb: 0.060}
  CB: {length: 0.2794, width: 0.2159, lgb: 0.132}           # cardboard, US Letter size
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
