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
