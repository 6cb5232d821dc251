# Merge the shards into the nondimensional + dimensional dataset, with a summary and a coverage figure, and the
# workspace W of its grip positions (an artifact of the dataset alone: the training copies it into the checkpoint).


rule merge_dataset:
    input:
        shards=expand("results/dataset/shards/{shard}.parquet", shard=shard_ids()),
    output:
        dataset="results/dataset/nfm_dataset.parquet",
        prov="results/dataset/nfm_dataset.prov.json",
        summary="results/dataset/summary.json",
    params:
        sampling=config["sampling"],
        simulation=config["simulation"],
        code=stage_code("merge_dataset"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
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
        figure=report("results/figures/dataset_coverage.png", caption="../report/dataset_coverage.rst", category="Dataset"),
    params:
        code=stage_code("dataset_coverage"),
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
        code=stage_code("workspace"),
    log:
        "results/logs/workspace.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/workspace.py"
