# The 3D referee beside the planar engine (docs/referee3d.md, src/paperfold/experiments/agreement.py): every
# rectangle scenario's open-loop trajectories executed unperturbed on both engines, one job per scenario, then one
# table (md, csv). Not part of TARGET=all: `make run TARGET=results/tables/referee_agreement.md`, or
# snakemake -j2 results/tables/referee_agreement.md


rule referee_shard:
    input:
        unpack(friction_inputs),
    output:
        shard="results/experiments/referee/{scenario}.json",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        methods=friction_methods(),
        mu=config["experiments"]["mu_s"],
        jaw_depth_m=config["robot"]["jaw"]["depth_m"],
        mu_pp=config["robot"]["mu_pp"],
        code=stage_code("referee_shard"),
    log:
        "results/logs/experiments/referee/{scenario}.log",
    threads: 1
    resources:
        mem_mb=1500,
        runtime=30,
    script:
        "../scripts/referee_shard.py"


rule referee_agreement:
    input:
        shards=expand("results/experiments/referee/{s}.json", s=referee_scenarios()),
    output:
        table="results/tables/referee_agreement.md",
        csv="results/tables/referee_agreement.csv",
        csv_sidecar="results/tables/referee_agreement.prov.json",
    params:
        scenarios=referee_scenarios(),
        code=stage_code("referee_agreement"),
        shard_code=stage_code("referee_shard"),
    log:
        "results/logs/tables/referee_agreement.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/referee_agreement.py"


# The width study in 3D (docs/referee3d.md, src/paperfold/experiments/width3d.py): the grid's perturbed trials of each
# narrow strip and its wide paper (the same seeds and draws) for every open-loop method, on the MuJoCo sheet of
# the true width; one job per scenario and method, then the table beside the planar grid's. Not part of
# TARGET=all: `make run TARGET=results/tables/width_study_3d.md` (about an hour on 2 cores).


rule width3d_trials:
    input:
        unpack(experiment_inputs),
    output:
        shard="results/experiments/width3d/{scenario}/{method}.parquet",
    params:
        spec=lambda wc: vars(experiment_spec(wc.scenario)),
        experiments=trial_settings(),
        code=stage_code("width3d_trials"),
    log:
        "results/logs/experiments/width3d/{scenario}/{method}.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    script:
        "../scripts/width3d_trials.py"


rule width_study_3d:
    input:
        trials="results/experiments/trials.parquet",
        shards=width3d_shards(),
    output:
        trials3d="results/experiments/width3d/trials.parquet",
        table="results/tables/width_study_3d.md",
        csv="results/tables/width_study_3d.csv",
        csv_sidecar="results/tables/width_study_3d.prov.json",
        figure="results/figures/width_study_3d.png",
    params:
        code=stage_code("width_study_3d"),
        shard_code=stage_code("width3d_trials"),
    log:
        "results/logs/tables/width_study_3d.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/width_study_3d.py"
