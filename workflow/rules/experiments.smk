# The simulated experiments of paper Sec. VI (DESIGN.md section 7, src/paperfold/robot/trials.py): every scenario
# (planning.scenarios, or experiments.scenarios, plus the narrow strips of experiments.narrow) x method
# (experiments.methods) x trial (experiments.trials) executed on the simulated sheet. One job per scenario and
# method runs its trials (a cluster is not flooded with one job per trial) into a parquet shard; the shards are
# merged into results/experiments/trials.parquet (one row per trial), then the tables and figures.
# Not cached in the output store: each row holds its CPU time, so the shards are not byte-reproducible.
from paperfold.robot.trials import ScenarioSpec, get_method


def experiment_scenarios():
    """The grid's scenarios: the config's (experiments.scenarios, else planning.scenarios), then the strips."""
    ex = config["experiments"]
    base = list(ex["scenarios"] or config["planning"]["scenarios"])
    return base + [f"{n['name']}_{n['crease']}" for n in ex["narrow"]]


def experiment_base_scenarios():
    """The grid's scenarios that are papers of their own (the execution figures; a strip folds like its paper)."""
    ex = config["experiments"]
    return list(ex["scenarios"] or config["planning"]["scenarios"])


def experiment_spec(name):
    return ScenarioSpec.from_config(name, config["papers"], config["experiments"]["narrow"])


def experiment_inputs(wildcards):
    """The trajectory (and sidecar) a job executes, and its method's further inputs."""
    m = get_method(wildcards.method)
    plan = experiment_spec(wildcards.scenario).plan
    traj = str(m.trajectory_path(plan))
    return {"trajectory": traj, "sidecar": traj[: -len(".csv")] + ".json", **m.input_paths(plan)}


def experiment_shards():
    return [f"results/experiments/shards/{s}/{m}.parquet" for s in experiment_scenarios()
            for m in config["experiments"]["methods"]]


def execution_figure_inputs(wildcards):
    out = {}
    for m in config["experiments"]["methods"]:
        meth = get_method(m)
        if meth.open_loop:  # a side view is the open-loop execution of a trajectory file
            out[m] = str(meth.trajectory_path(experiment_spec(wildcards.scenario).plan))
    return out


rule experiment_trials:
    input:
        unpack(experiment_inputs),
    output:
        shard="results/experiments/shards/{scenario}/{method}.parquet",
    wildcard_constraints:
        scenario=r"[A-Za-z0-9]+_(half|\d*\.?\d+)",
        method=r"[a-z_]+",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments=config["experiments"],
        papers=config["papers"],
        code=stage_code("experiment_trials"),
    log:
        "results/logs/experiments/{scenario}/{method}.log",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    script:
        "../scripts/experiment_trials.py"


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
    wildcard_constraints:
        scenario=r"[A-Za-z0-9]+_(half|\d*\.?\d+)",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments=config["experiments"],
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
        "results/experiments/trials.parquet",
        "results/tables/fold_results.md",
        "results/tables/width_study.md",
        "results/figures/fold_boxplots.png",
        expand("results/figures/executions/{s}.png", s=experiment_base_scenarios()),
