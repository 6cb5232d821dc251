# The friction-sensitivity report (docs/experiments.md, src/paperfold/experiments/friction.py): each base scenario's
# open-loop trajectories executed unperturbed at every coefficient of experiments.friction_sweep (mu_k = mu_s),
# one job per scenario, then one table (md, csv) and one figure. A report, not a fit: the grid keeps mu_s.
# The helpers (friction_methods, friction_inputs) are in common.smk.


rule friction_shard:
    input:
        unpack(friction_inputs),
    output:
        shard="results/experiments/friction/{scenario}.parquet",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        methods=friction_methods(),
        sweep=list(config["experiments"]["friction_sweep"]),
        experiments={k: config["experiments"][k] for k in ("resolution", "simulator")},
        jaw_depth_m=config["robot"]["jaw"]["depth_m"],
        mu_pp=config["robot"]["mu_pp"],
        code=stage_code("friction_shard"),
    log:
        "results/logs/experiments/friction/{scenario}.log",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    script:
        "../scripts/friction_shard.py"


rule friction_sensitivity:
    input:
        shards=expand("results/experiments/friction/{s}.parquet", s=experiment_base_scenarios()),
    output:
        table="results/tables/friction_sensitivity.md",
        csv=report("results/tables/friction_sensitivity.csv", caption="../report/friction_sensitivity.rst",
                   category="Experiments"),
        csv_sidecar="results/tables/friction_sensitivity.prov.json",
        figure=report("results/figures/friction_sensitivity.png", caption="../report/friction_sensitivity.rst",
                      category="Experiments"),
        figure_sidecar="results/figures/friction_sensitivity.prov.json",
    params:
        scenarios=experiment_base_scenarios(),
        sweep=list(config["experiments"]["friction_sweep"]),
        code=stage_code("friction_sensitivity"),
        shard_code=stage_code("friction_shard"),
    log:
        "results/logs/tables/friction_sensitivity.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/friction_sensitivity.py"
