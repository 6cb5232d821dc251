import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm import NFM
from paperfold.nfm.evaluate import plot_manifolds
from paperfold.nfm.train import plot_loss_curve

redirect(snakemake)
plot_manifolds(NFM.load(snakemake.input.model), snakemake.output.force, snakemake.output.alpha,
               dict(snakemake.params.penalties))
plot_loss_curve(snakemake.input.metrics, snakemake.output.loss)
