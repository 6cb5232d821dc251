"""The width study in 3D (docs/referee3d.md, "The width study in 3D"): the grid's perturbed trials of the narrow
strips and their wide papers executed on the full-width MuJoCo sheet, beside the planar engine's.

The planar rod cannot see the width (it cancels from ``L_gb``), so the grid's narrow strip folds as its wide
paper. Here each trial of a width-study scenario (a narrow strip ``A4n_half`` and the paper it is cut from,
``A4_half``) runs on the equilateral strip mesh of the sheet's true width (:func:`width_settings`), with the
trial's own perturbation: :func:`~paperfold.experiments.grid.run_trial` with the method's runner replaced by the
3D engine's (:func:`mujoco_method`), so the seed, the draw and the row are the grid's (trial ``k`` of
``A4n_half`` meets the same table, paper and jitter on both engines).
:func:`paperfold.experiments.tables.width_study_3d` puts the two engines' summaries side by side with the
paper's Table II.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from paperfold.experiments.grid import Method, TrialSettings, get_method, run_trial
from paperfold.planning.scenarios import Scenario
from paperfold.referee.mujoco.engine import MujocoSettings, execute_mujoco

__all__ = ["WIDTH_EDGE_MAX_M", "WIDTH_MIN_ACROSS", "mujoco_method", "width_settings", "width_trials"]

#: the full-width sheet's triangles are no larger than this [m] (docs/referee3d.md: the hanging strip within 2.2 %
#: of the exact elastica at 1.5 cm on a 21 cm sheet)
WIDTH_EDGE_MAX_M = 0.015
#: and there are at least this many across the width (a 2.5 cm strip: 5 mm triangles)
WIDTH_MIN_ACROSS = 5


def width_settings(width_m: float, base: MujocoSettings | None = None, edge_max_m: float = WIDTH_EDGE_MAX_M,
                   min_across: int = WIDTH_MIN_ACROSS) -> MujocoSettings:
    """The 3D engine's settings for a sheet ``width_m`` wide: the equilateral strip mesh (``mesh="strip"``) of
    ``across = max(min_across, ceil(width / edge_max_m))`` triangles across, their side ``width / across``, the
    clamp at the element's hinge (``hinge_clamp``: the last clamped column half a column inside the free length,
    so that the element is clamped at the clamp line), three columns in the jaw; the rest of ``base``'s."""
    if not (math.isfinite(width_m) and width_m > 0):
        raise ValueError(f"the sheet's width must be positive, got {width_m!r}")
    across = max(int(min_across), int(math.ceil(width_m / edge_max_m - 1e-9)))
    return dataclasses.replace(MujocoSettings() if base is None else base, mesh="strip", edge_m=width_m / across,
                               across=across, hinge_clamp=True, clamped_columns=3)


def mujoco_method(name: str, base: MujocoSettings | None = None) -> Method:
    """The grid's open-loop method ``name`` with its runner on the 3D engine: the trial's trajectory executed on
    the full-width sheet of :func:`width_settings` (``base`` the engine's other settings), with the trial's
    perturbation, the layers in contact with the friction of the trial settings' ``simulator["mu_pp"]`` (config
    ``robot.mu_pp``; absent: none), as on the planar engine. The 3D engine counts no snaps: the row's
    ``snap_events`` is -1 and the snaps' energies NaN."""
    m = get_method(name)
    if not m.open_loop:
        raise ValueError(f"method {name!r} is not open loop: the closed loop runs on the planar engine only")

    def run(inp) -> dict:
        sc = inp.scenario
        if sc.profile != "uniform":
            raise ValueError(f"{sc.name}: the 3D width study meshes rectangles only (profile {sc.profile!r})")
        mu_pp = (inp.settings.simulator or {}).get("mu_pp")
        st = width_settings(sc.width, base).with_mu_pp(mu_pp)
        ex = execute_mujoco(inp.poses, inp.c_m, sc.length, sc.width, inp.lgb_plan_m,
                            jaw_depth_m=inp.settings.jaw_depth_m, settings=st, perturbation=inp.perturbation)
        done = ex.status != "error"
        return {"fold_length_m": ex.fold_length_m, "fold_left_m": ex.fold_left_m, "fold_right_m": ex.fold_right_m,
                "sliding_m": ex.sliding_m, "sliding_left_m": ex.sliding_left_m,
                "sliding_right_m": ex.sliding_right_m, "spin_error_deg": ex.spin_error_deg, "snap_events": -1,
                "max_gripper_force_over_weight": math.nan, "completed": done,
                "completed_waypoints": ex.waypoints if done else 0, "waypoints": ex.waypoints,
                "failure": ex.failure, "status": ex.status, "no_fold_reason": ex.no_fold_reason or ""}

    return Method(m.name, m.trajectory, run, dict(m.inputs), f"{m.description} (on the 3D sheet)", True)


def width_trials(scenario: Scenario, methods, trials: int, settings: TrialSettings, root="results/trajectories",
                 base: MujocoSettings | None = None, config_digest: str = "", code_version: str = "",
                 log=print) -> list[dict]:
    """The rows (the grid's :data:`~paperfold.experiments.grid.COLUMNS`) of ``trials`` perturbed trials of each
    open-loop method of ``methods`` on the 3D sheet of ``scenario``'s width; ``settings`` the grid's
    :class:`~paperfold.experiments.grid.TrialSettings` (seed, frictions, spreads, jaw)."""
    rows = []
    for name in methods:
        m = mujoco_method(name, base)
        for k in range(int(trials)):
            row = run_trial(scenario, m, k, settings, trajectory=m.trajectory_path(scenario.plan, Path(root)),
                            config_digest=config_digest, code_version=code_version)
            log(f"{scenario.name} {name} trial {k}: {row['status']}, fold {1e3 * row['fold_length_m']:.2f} mm, "
                f"sliding {1e3 * row['sliding_m']:.2f} mm, spin {row['spin_error_deg']:+.3f} deg "
                f"({row['cpu_seconds']:.1f} CPU-s)")
            rows.append(row)
    return rows
