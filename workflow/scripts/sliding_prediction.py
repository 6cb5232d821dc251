import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
import pandas as pd
from _log import redirect

from paperfold.experiments.markdown import write_md_csv
from paperfold.experiments.prediction import COLUMNS, prediction_row, render_markdown
from paperfold.planning.sheet import SheetManifold
from paperfold.provenance import provenance_record, utc_now, write_sidecar

redirect(snakemake)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
mu_s, mu_k = float(snakemake.params.mu_s), float(snakemake.params.mu_k)
sm = SheetManifold.load(snakemake.input.manifold)
rows = []
for scenario, path in zip(snakemake.params.scenarios, snakemake.input.trajectories):
    paper = scenario.split("_")[0]
    rows.append(prediction_row(scenario, path, sm, papers[paper], mu_s, mu_k))
    print({k: rows[-1][k] for k in ("scenario", "method", "predicted_peak_demand", "sliding_mm")})
# the table's note names the code; its whole record is the csv's sidecar
write_md_csv(pd.DataFrame(rows, columns=list(COLUMNS)), snakemake.output.table, snakemake.output.csv,
             render_markdown(rows, f"code {snakemake.params.code}, {utc_now()}"), float_format="%.6g")
write_sidecar(snakemake.output.csv, provenance_record({"mu_s": mu_s, "mu_k": mu_k, "papers": papers},
                                                      inputs=list(snakemake.input.trajectories), kind="table"))
