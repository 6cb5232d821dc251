# The 3D referee beside the planar engine (docs/referee3d.md, src/paperfold/referee3d/agreement.py): every
# rectangle scenario's open-loop trajectories executed unperturbed on both engines, one job per scenario, then one
# table (md, csv). Not part of TARGET=all: `make run TARGET=results/tables/referee_agreement.md`, or
# snakemake -j2 results/tables/referee_agreement.md


rule referee_shard:
    input:
        unpack(friction_inputs),
    output:
        shard="results/experiments/referee/{scenario}.json",
    wildcard_constraints:
        scenario=r"[A-Za-z0-9]+_(half|\d*\.?\d+)",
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
