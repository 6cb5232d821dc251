# A SLURM cluster (snakemake-executor-plugin-slurm, pinned in environment.lock). Use:
#   SNAKEMAKE_OUTPUT_CACHE=/shared/lab/paperfold-store snakemake --profile workflow/profiles/slurm all --configfile profiles/paper.yaml
# The workflow profile (workflow/profiles/default) still applies underneath for what is not set here. The store
# must be on a file system every node sees. Set the account and partition of your cluster below (or with
# --default-resources slurm_account=... slurm_partition=...). The Snakefile's `localrules:` (merges, tables,
# figures: jobs of seconds) run in this snakemake process, not through the queue. The numeric paths every job takes
# (NumPy, Numba, PyTorch, OpenBLAS on their AVX2 paths) are set by the Snakefile and passed to each cluster job
# through its `envvars:`, so mixed x86-64 nodes with AVX2 give the same bytes (docs/provenance.md#pinned-numeric-paths).
executor: slurm
jobs: 100
cache: []
rerun-incomplete: true
latency-wait: 60
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  mem_mb: 2000
  runtime: 30
  cpus_per_task: 1
# per-rule resources beyond each rule's own (its `resources:`): the long or wide jobs
set-resources:
  train_nfm:
    mem_mb: 8000
    runtime: 120
    cpus_per_task: 4
  simulate_shard:
    runtime: 60
  offline_times:
    cpus_per_task: 2
# the job's cores; training itself runs on the config's `training: threads` (the weights depend on it)
set-threads:
  train_nfm: 4
# shard jobs last seconds to minutes: four shards per cluster job (the paper profile's 16 shards: 4 jobs), the
# baseline trajectories (one per scenario and method) in one job, and the experiment grid's jobs (one per scenario
# and method, each running its trials) three to a cluster job, so a queue is not flooded with tiny jobs
groups:
  simulate_shard: shards
  baseline_trajectory: baselines
  experiment_trials: experiments
group-components:
  shards: 4
  baselines: 21
  experiments: 3
