import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.verification import write_verification_table

redirect(snakemake)
write_verification_table(snakemake.input.reports, snakemake.output.table, snakemake.output.csv,
                         snakemake.input.accuracy)
