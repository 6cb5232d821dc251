import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import read_trials, write_width_study

redirect(snakemake)
print(write_width_study(read_trials(snakemake.input.trials), snakemake.output.table, snakemake.output.csv).to_string())
