import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.nfm.evaluate import evaluate_files
from paperfold.rod.sheet import sheet_profile

redirect(snakemake)
# the sheets whose whole-sheet demand is checked: every rectangular paper (D assumes a uniform width), l_s up to
# the sheet's length less the planner's margin
margin = float(snakemake.params.length_margin_m)
sheets = {name: (p["length"] / p["lgb"], (p["length"] - margin) / p["lgb"])
          for name, p in dict(snakemake.params.papers).items() if sheet_profile(name) == "uniform"}
print(evaluate_files(snakemake.input.model, snakemake.input.holdout, snakemake.output.accuracy, sheets=sheets))
