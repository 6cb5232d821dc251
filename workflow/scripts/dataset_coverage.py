import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.dataset import plot_coverage

redirect(snakemake)
plot_coverage(snakemake.input.dataset, snakemake.output.figure)
