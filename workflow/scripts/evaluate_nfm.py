import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.evaluate import evaluate_files

redirect(snakemake)
print(evaluate_files(snakemake.input.model, snakemake.input.holdout, snakemake.output.accuracy))
