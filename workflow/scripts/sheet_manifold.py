import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.manifold.dataset import read_dataset
from paperfold.manifold.workspace import read_workspace
from paperfold.nfm.model import NFM
from paperfold.planning.sheet import SHEET_CODE, build_sheet_manifold
from paperfold.provenance import file_sha256, provenance_record, write_sidecar

redirect(snakemake)
cols, prov = read_dataset(snakemake.input.dataset)
ws, _ = read_workspace(snakemake.input.workspace)
spacing = float(snakemake.params.spacing)
model = NFM.load(snakemake.input.model, code_version=snakemake.params.model_code)
sm = build_sheet_manifold(cols, ws, spacing, model=model, metadata={
    "dataset_version": prov.get("dataset_version"), "dataset_sha256": file_sha256(snakemake.input.dataset),
    "model_sha256": file_sha256(snakemake.input.model)})
sm.save(snakemake.output.manifold)
write_sidecar(snakemake.output.manifold, provenance_record({"spacing_bar": spacing},
                                                           inputs=[snakemake.input.dataset, snakemake.input.workspace,
                                                                   snakemake.input.model],
                                                           code=SHEET_CODE, kind="sheet_manifold"))
print(f"sheet manifold: {sm.table.shape} nodes of {spacing} L_gb from {sm.metadata['rows']} rows; lift curve "
      f"{len(sm.lift['ls_bar'])} states up to l_s_bar = {sm.lift['ls_bar'][-1]:.2f}")
