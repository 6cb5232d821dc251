# The simulated experiments of paper Sec. VI (docs/design.md section 7, src/paperfold/experiments/grid.py): every scenario
# (planning.scenarios, or experiments.scenarios, plus the narrow strips of experiments.narrow) x method
# (experiments.methods) x trial (experiments.trials) executed on the simulated sheet. One job per scenario and
# method runs its trials (a cluster is not flooded with one job per trial) into a parquet shard; the shards are
# merged into results/experiments/trials.parquet (one row per trial), then the tables and figures.
# Not cached in the output store: each row holds its CPU time, so the shards are not byte-reproducible.
# The helpers (experiment_scenarios, experiment_inputs, ...) are in common.smk.


rule experiment_trials:
    input:
        unpack(experiment_inputs),
    output:
        shard="results/experiments/shards/{scenario}/{method}.parquet",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments=trial_settings(),
        method_config=method_config,
        code=stage_code("experiment_trials"),
        method_code=method_code,
    log:
        "results/logs/experiments/{scenario}/{method}.log",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    script:
        "../scripts/experiment_trials.py"


# The grid again with every trial's inputs nudged by experiments.sensitivity_rel (paperfold.experiments.grid.nudge_inputs),
# and the trials whose status or fold changes (docs/experiments.md, "A grid robust to round-off"); not part of `all`.
rule sensitivity_trials:
    input:
        unpack(experiment_inputs),
    output:
        shard="results/experiments/sensitivity/{scenario}/{method}.parquet",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments=sensitivity_settings(),
        method_config=method_config,
        code=stage_code("experiment_trials"),
        method_code=method_code,
    log:
        "results/logs/experiments/sensitivity/{scenario}/{method}.log",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    script:
        "../scripts/experiment_trials.py"


rule grid_sensitivity:
    input:
        trials="results/experiments/trials.parquet",
        shards=sensitivity_shards(),
    output:
        trials="results/experiments/sensitivity/trials.parquet",
        table="results/tables/grid_sensitivity.md",
        csv="results/tables/grid_sensitivity.csv",
    params:
        rel=config["experiments"]["sensitivity_rel"],
        code=stage_code("grid_sensitivity"),
    log:
        "results/logs/tables/grid_sensitivity.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/grid_sensitivity.py"


rule merge_trials:
    input:
        shards=experiment_shards(),
    output:
        trials="results/experiments/trials.parquet",
    params:
        code=stage_code("experiment_trials"),
        merge_code=stage_code("merge_trials"),
    log:
        "results/logs/experiments/merge_trials.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/merge_trials.py"


rule fold_results:
    input:
        trials="results/experiments/trials.parquet",
    output:
        table="results/tables/fold_results.md",
        csv=report("results/tables/fold_results.csv", caption="../report/fold_results.rst", category="Experiments"),
    params:
        scenarios=experiment_scenarios(),
        code=stage_code("fold_results"),
    log:
        "results/logs/tables/fold_results.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/fold_results.py"


rule width_study:
    input:
        trials="results/experiments/trials.parquet",
    output:
        table="results/tables/width_study.md",
        csv=report("results/tables/width_study.csv", caption="../report/width_study.rst", category="Experiments"),
    params:
        code=stage_code("width_study"),
    log:
        "results/logs/tables/width_study.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/width_study.py"


rule fold_boxplots:
    input:
        trials="results/experiments/trials.parquet",
    output:
        figure=report("results/figures/fold_boxplots.png", caption="../report/fold_boxplots.rst", category="Experiments"),
    params:
        scenarios=experiment_scenarios(),
        methods=config["experiments"]["methods"],
        code=stage_code("fold_boxplots"),
    log:
        "results/logs/experiments/fold_boxplots.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/fold_boxplots.py"


rule execution_figure:
    input:
        unpack(execution_figure_inputs),
    output:
        figure=report("results/figures/executions/{scenario}.png", caption="../report/execution_figure.rst", category="Experiments"),
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments={k: config["experiments"][k] for k in ("mu_s", "mu_k", "resolution", "simulator", "figure_instants")},
        code=stage_code("execution_figure"),
    log:
        "results/logs/experiments/{scenario}_figure.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=30,
    script:
        "../scripts/execution_figure.py"


rule experiments:
    input:
        experiment_outputs(),
