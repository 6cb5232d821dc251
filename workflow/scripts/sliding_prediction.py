import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
import pandas as pd
from _log import redirect

from paperfold.experiments.prediction import COLUMNS, prediction_row, render_markdown
from paperfold.planning.sheet import SheetManifold
from paperfold.provenance import atomic_path, atomic_write_text, provenance_record, utc_now, write_sidecar

redirect(snakemake)
papers = {k: dict(v) for k, v in dict(snakemake.params.papers).items()}
mu_s, mu_k = float(snakemake.params.mu_s), float(snakemake.params.mu_k)
sm = SheetManifold.load(snakemake.input.manifold)
rows = []
for scenario, path in zip(snakemake.params.scenarios, snakemake.input.trajectories):
    paper = scenario.split("_")[0]
    rows.append(prediction_row(scenario, path, sm, papers[paper], mu_s, mu_k))
    print({k: rows[-1][k] for k in ("scenario", "method", "predicted_peak_demand", "sliding_mm")})
atomic_write_text(snakemake.output.table,
                  render_markdown(rows, f"code {snakemake.params.code}, {utc_now()}"))
with atomic_path(snakemake.output.csv) as tmp:
    pd.DataFrame(rows, columns=list(COLUMNS)).to_csv(tmp, index=False, float_format="%.6g")
write_sidecar(snakemake.output.csv, provenance_record({"mu_s": mu_s, "mu_k": mu_k, "papers": papers},
                                                      inputs=list(snakemake.input.trajectories), kind="table"))
