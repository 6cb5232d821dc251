import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.trajectories import plot_trajectory
from paperfold.nfm.model import NFM
from paperfold.planning.tabulation import GridManifold
from paperfold.trajectory import read_trajectory

redirect(snakemake)
model = NFM.load(snakemake.input.model)
df, meta = read_trajectory(snakemake.input.trajectory)
plot_trajectory(df, meta, GridManifold.load(snakemake.input.grid), model.workspace_outline(), snakemake.output.figure)
