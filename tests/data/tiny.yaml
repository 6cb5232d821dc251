# A CI-sized pipeline (tests/test_pipeline.py): few coarse families in two shards, a small network, one scenario.
# Merged over config.yaml (snakemake --configfile tests/data/tiny.yaml).
sampling: {ls_min: 0.3, ls_max: 6.84, ls_step: 0.4, step: 0.2, dl: 0.04, min_edges: 30, n_shards: 2}
evaluation: {holdout_every: 8}
training: {hidden: [24, 24], epochs: 12, final_epochs: 3, patience: 4, threads: 1}
# TT: a made-up sheet, long enough (10 L_gb) that the tiny network's crude l_s never meets the sheet-length limit;
# its creases lie where the coarse families cover the workspace
papers: {TT: {length: 1.0, width: 0.2, lgb: 0.1}}
planning: {scenarios: [TT_0.25, TT_0.2], delta_m: 0.004, grid_spacing_bar: 0.04}
# the experiment grid at CI size (tests/test_experiments.py): one scenario and a narrow strip of it, two trials, a
# coarse sheet (30 edges of at most 5 cm: 3.3 cm on TT's 1 m) so that an execution takes about a second
experiments:
  trials: 2
  scenarios: [TT_0.25]
  methods: [intuitive, sota, nfm_open]
  narrow: [{name: TTn, paper: TT, width: 0.05, crease: "0.25"}]
  resolution: {min_edges: 30, max_edge_m: 0.05}
  figure_instants: 3
  friction_sweep: [0.12, 0.5]
