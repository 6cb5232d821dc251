import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
from _log import redirect

from paperfold.calibration import plot_curve
from paperfold.units import Paper

redirect(snakemake)  # noqa: F821
fields = ("length", "width", "lgb", "penalty_ls_bar")  # a paper's planning settings (start_m) are not its material
papers = {k: Paper(k, **{f: v[f] for f in fields if f in v}) for k, v in snakemake.params.papers.items()}  # noqa: F821
plot_curve(snakemake.input.curve, snakemake.output.figure, papers)  # noqa: F821
