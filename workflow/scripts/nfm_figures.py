import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.nfm import plot_loss_curve, plot_manifolds
from paperfold.nfm.model import NFM

redirect(snakemake)
plot_manifolds(NFM.load(snakemake.input.model), snakemake.output.force, snakemake.output.alpha,
               dict(snakemake.params.penalties))
plot_loss_curve(snakemake.input.metrics, snakemake.output.loss)
