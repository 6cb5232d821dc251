# Merge the shards into the nondimensional + dimensional dataset, with a summary and a coverage figure, and the
# workspace W of its grip positions (an artifact of the dataset alone: the training copies it into the checkpoint).


rule merge_dataset:
    input:
        shards=expand("results/dataset/shards/{shard}.parquet", shard=shard_ids()),
    output:
        dataset="results/dataset/nfm_dataset.parquet",
        summary="results/dataset/summary.json",
    params:
        sampling=config["sampling"],
        simulation=config["simulation"],
        code=CODE_VERSION,
    log:
        "results/logs/merge_dataset.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/merge_dataset.py"


rule dataset_coverage:
    input:
        dataset="results/dataset/nfm_dataset.parquet",
    output:
        figure="results/figures/dataset_coverage.png",
    params:
        code=CODE_VERSION,
    log:
        "results/logs/dataset_coverage.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/dataset_coverage.py"


rule workspace:
    input:
        dataset="results/dataset/nfm_dataset.parquet",
    output:
        workspace="results/dataset/workspace.json",
        figure="results/figures/workspace.png",
    params:
        code=CODE_VERSION,
    log:
        "results/logs/workspace.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/workspace.py"
