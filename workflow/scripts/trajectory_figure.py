import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.trajectories import plot_trajectory
from paperfold.nfm.model import checkpoint_workspace
from paperfold.planning.tabulation import GridManifold
from paperfold.trajectory import read_trajectory

redirect(snakemake)
df, meta = read_trajectory(snakemake.input.trajectory)
plot_trajectory(df, meta, GridManifold.load(snakemake.input.grid), checkpoint_workspace(snakemake.input.model),
                snakemake.output.figure)
