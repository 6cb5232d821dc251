# The neural force manifold: held-out DER families, training, accuracy, figures (paper Sec. IV-B, Fig. 5).


rule holdout_dataset:
    output:
        holdout="results/dataset/holdout.parquet",
    params:
        sampling=config["sampling"],
        simulation=config["simulation"],
        every=config["evaluation"]["holdout_every"],
        code=stage_code("holdout_dataset"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/holdout_dataset.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/holdout_dataset.py"


rule train_nfm:
    input:
        dataset="results/dataset/nfm_dataset.parquet",
        workspace="results/dataset/workspace.json",
    output:
        model="results/model/nfm.pt",
        prov="results/model/nfm.prov.json",
        metrics="results/model/metrics.csv",
    params:
        training=config["training"],
        code=stage_code("train_nfm"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/train_nfm.log",
    threads: config["training"]["threads"]
    resources:
        mem_mb=4000,
        runtime=60,
    script:
        "../scripts/train_nfm.py"


rule evaluate_nfm:
    input:
        model="results/model/nfm.pt",
        holdout="results/dataset/holdout.parquet",
    output:
        accuracy="results/model/accuracy.json",
    params:
        papers=config["papers"],
        length_margin_m=config["planning"]["length_margin_m"],
        code=stage_code("evaluate_nfm"),
    log:
        "results/logs/evaluate_nfm.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/evaluate_nfm.py"


rule nfm_figures:
    input:
        model="results/model/nfm.pt",
        prov="results/model/nfm.prov.json",
        metrics="results/model/metrics.csv",
    output:
        force=report("results/figures/force_manifold.png", caption="../report/force_manifold.rst", category="Network"),
        alpha=report("results/figures/alpha_manifold.png", caption="../report/alpha_manifold.rst", category="Network"),
        loss=report("results/figures/nfm_loss.png", caption="../report/nfm_loss.rst", category="Network"),
    params:
        penalties=penalty_levels(),
        code=stage_code("nfm_figures"),
    log:
        "results/logs/nfm_figures.log",
    threads: 1
    resources:
        mem_mb=2000,
        runtime=5,
    script:
        "../scripts/nfm_figures.py"
