import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
from _log import redirect

from paperfold.lgb import write_curve

redirect(snakemake)  # noqa: F821
cfg = snakemake.params.calibration  # noqa: F821
write_curve(snakemake.output.curve, cfg["lbar_min"], cfg["lbar_max"], cfg["n_points"], cfg["n_edges"],  # noqa: F821
            config=dict(cfg))
