import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
from _log import redirect

from paperfold.calibration import plot_curve
from paperfold.units import Paper

redirect(snakemake)  # noqa: F821
papers = {k: Paper.from_config(k, v) for k, v in snakemake.params.papers.items()}  # noqa: F821
plot_curve(snakemake.input.curve, snakemake.output.figure, papers)  # noqa: F821
