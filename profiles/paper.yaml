# Paper-scale force-manifold dataset (>= 95,796 samples up to ls_bar = 6.84, like the paper's).
# Use:  snakemake -j2 --configfile profiles/paper.yaml <target>   (merged over config.yaml)
sampling:
  ls_min: 0.3
  ls_max: 6.84
  ls_step: 0.0175
  step: 0.03
  dl: 0.015
  min_edges: 80
  n_shards: 16
