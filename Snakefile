# paperfold: neural force manifolds for robotic paper folding. See README.md and ../shared/DESIGN.md.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/calibration.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/dataset.smk"


rule all:
    input:
        "results/calibration/lgb_curve.parquet",
        "results/figures/lgb_calibration.png",
        "results/dataset/nfm_dataset.parquet",
        "results/figures/dataset_coverage.png",
