import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.tables import read_trials, write_fold_results

redirect(snakemake)
summ = write_fold_results(read_trials(snakemake.input.trials), snakemake.output.table, snakemake.output.csv,
                          scenarios=list(snakemake.params.scenarios))
print(summ.to_string())
