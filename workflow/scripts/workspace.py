import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.figures.dataset import plot_workspace
from paperfold.manifold.workspace_file import write_workspace

redirect(snakemake)
ws = write_workspace(snakemake.input.dataset, snakemake.output.workspace)
plot_workspace(ws, snakemake.input.dataset, snakemake.output.figure)
print(f"workspace: scale {ws.scale:.4f}, area {ws.area:.4f}, {len(ws.rings)} rings")
