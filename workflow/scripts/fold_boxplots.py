import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import read_trials
from paperfold.figures.experiments import plot_fold_boxplots

redirect(snakemake)
plot_fold_boxplots(read_trials(snakemake.input.trials), snakemake.output.figure,
                   scenarios=list(snakemake.params.scenarios), methods=list(snakemake.params.methods))
