# DER simulations of the suspended region, one job per shard (docs/design.md sections 2 and 3).


rule simulate_shard:
    output:
        shard="results/dataset/shards/{shard}.parquet",
        prov="results/dataset/shards/{shard}.prov.json",
    params:
        index=shard_index,
        sampling=config["sampling"],
        simulation=config["simulation"],
        code=stage_code("simulate_shard"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/simulate/{shard}.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/simulate_shard.py"
