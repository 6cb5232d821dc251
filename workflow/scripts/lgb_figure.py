import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))  # noqa: F821
from _log import redirect

from paperfold.config import paper_from_entry
from paperfold.figures.lgb import plot_curve

redirect(snakemake)  # noqa: F821
papers = {k: paper_from_entry(k, v) for k, v in snakemake.params.papers.items()}  # noqa: F821
plot_curve(snakemake.input.curve, snakemake.output.figure, papers)  # noqa: F821
