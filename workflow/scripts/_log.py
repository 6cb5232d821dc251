"""Send a Snakemake script's stdout/stderr to its rule's log file."""

import sys


def redirect(snakemake) -> None:
    if snakemake.log:
        f = open(snakemake.log[0], "w", buffering=1)
        sys.stdout = sys.stderr = f
