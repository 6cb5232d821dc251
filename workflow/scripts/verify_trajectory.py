import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.verification import verify_trajectory
from paperfold.manifold.dataset import sample_config
from paperfold.nfm.model import NFM
from paperfold.provenance import atomic_write_text, dumps, file_sha256

redirect(snakemake)
jaw = dict(snakemake.params.jaw)
rep = verify_trajectory(snakemake.input.trajectory, NFM.load(snakemake.input.model), points=snakemake.params.points,
                        sample_config=sample_config(dict(snakemake.params.sampling), dict(snakemake.params.simulation)),
                        jaw=(float(jaw["depth_m"]), float(jaw["clearance_m"])))
rep["provenance"] = {"model_sha256": file_sha256(snakemake.input.model), "code_version": snakemake.params.code,
                     "trajectory_sha256": file_sha256(snakemake.input.trajectory)}
atomic_write_text(snakemake.output.report, dumps(rep))
print({k: rep.get(k) for k in ("scenario", "method", "status", "solved", "points", "network_error", "seconds")})
