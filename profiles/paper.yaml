# Paper-scale force-manifold dataset (>= 95,796 samples up to ls_bar = 6.84, like the paper's).
# Use:  snakemake -j2 <target> --configfile profiles/paper.yaml   (merged over config.yaml; the option takes
# several files, so it goes after the target)
sampling:
  ls_min: 0.3
  ls_max: 6.84
  ls_step: 0.017
  step: 0.03
  dl: 0.0125
  min_edges: 80
  n_shards: 16
