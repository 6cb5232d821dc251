# The hanging-test calibration curve eps(lbar) for `paperfold measure-lgb` (paper Fig. 8).


rule lgb_curve:
    output:
        curve="results/calibration/lgb_curve.parquet",
    params:
        calibration=config["calibration"],
        code=stage_code("lgb_curve"),
    # versioned in the output store (SNAKEMAKE_OUTPUT_CACHE, ./store by default): see docs/provenance.md
    cache: True
    log:
        "results/logs/lgb_curve.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    script:
        "../scripts/lgb_curve.py"


rule lgb_figure:
    input:
        curve="results/calibration/lgb_curve.parquet",
    output:
        figure=report("results/figures/lgb_calibration.png", caption="../report/lgb_calibration.rst", category="Calibration"),
    params:
        papers=config["papers"],
        code=stage_code("lgb_figure"),
    log:
        "results/logs/lgb_figure.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    script:
        "../scripts/lgb_figure.py"
