import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.trajectories import plot_methods
from paperfold.nfm.model import NFM
from paperfold.trajectory import read_trajectory

redirect(snakemake)
paths = {m: read_trajectory(getattr(snakemake.input, m)) for m in ("nfm", "sota", "intuitive")}
plot_methods(paths, NFM.load(snakemake.input.model), snakemake.output.figure, snakemake.params.mu_s)
