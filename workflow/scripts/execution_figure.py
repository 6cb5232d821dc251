import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir)))
from _log import redirect

from paperfold.experiments.grid import TrialSettings
from paperfold.figures.experiments import plot_executions
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import read_sidecar
from paperfold.referee.core import TrajectoryError
from paperfold.referee.planar.execute import execution_frames, load_trajectory
from paperfold.rod.sheet_simulator import ExecutionError

redirect(snakemake)
spec = Scenario(**dict(snakemake.params.spec))
experiments = dict(snakemake.params.experiments)
st = TrialSettings.from_config(experiments)
frames = {}
for method, path in dict(snakemake.input).items():
    try:
        poses, meta = load_trajectory(path)
        frames[method] = execution_frames(poses, float(meta["scenario"]["C_m"]), spec.length, spec.width,
                                          float(meta["scenario"]["lgb_m"]), spec.profile, st.mu_s, st.mu_k,
                                          st.resolution or None, st.simulator or None, method=method)
    except TrajectoryError as e:
        reason = read_sidecar(path, ".json").get("reason")
        frames[method] = f"no execution: {reason or e}"
    except (ExecutionError, ValueError) as e:
        frames[method] = f"no execution: {e}"
    print(method, frames[method] if isinstance(frames[method], str) else
          f"{len(frames[method].shapes_m)} shapes, sliding {1e3 * frames[method].sliding_m:.1f} mm")
plot_executions(frames, spec.name, snakemake.output.figure, instants=int(experiments["figure_instants"]))
