"""One trajectory executed on a chosen referee with a seed's draw of the config's spreads: what
``paperfold execute`` and ``paperfold fold`` call.

The engine's choice and the perturbation are the grid's: ``planar`` is :func:`paperfold.referee.planar.execute.execute`
(each half's friction, the true ``L_gb``, the jitter of :func:`~paperfold.referee.core.draw_perturbation`);
``mujoco`` is :func:`paperfold.referee.mujoco.engine.execute_mujoco` on the referee's ribbon, or on the full-width
sheet of the width study (:func:`paperfold.experiments.width3d.width_settings`) where a width is given, with one
friction coefficient (the draw's ``mu_k = mu_s``). A seed is that of a grid trial's row, so a row repeats with the
config's spreads and resolution.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from paperfold.config import PerturbationSpreadConfig
from paperfold.defaults import JAW_DEPTH_M, MU_K, MU_S
from paperfold.experiments.width3d import width_settings
from paperfold.referee.core import Perturbation, draw_perturbation
from paperfold.referee.mujoco.engine import STRIP_WIDTH_M, MujocoExecution, MujocoSettings, execute_mujoco
from paperfold.referee.planar.execute import Execution, execute

__all__ = ["ENGINES", "execute_seeded", "seeded_perturbation"]

#: the referees a trajectory can be executed on
ENGINES = ("planar", "mujoco")


def seeded_perturbation(seed: int | None, n_waypoints: int, mu_s: float = MU_S, mu_k: float = MU_K,
                        spread: Mapping | PerturbationSpreadConfig | None = None) -> Perturbation:
    """The draw of the trial with ``seed`` around ``mu_s``, ``mu_k`` with the config's ``spread`` (a grid row's seed
    repeats its trial), or without a seed the nominal execution on that table."""
    if seed is None:
        return Perturbation.nominal(mu_s, mu_k)
    return draw_perturbation(np.random.default_rng(seed), n_waypoints, mu_s, mu_k, spread)


def execute_seeded(engine: str, poses_m: np.ndarray, c_m: float, length_m: float, lgb_m: float, *,
                   width_m: float | None = None, profile: str = "uniform", seed: int | None = None,
                   spread: Mapping | PerturbationSpreadConfig | None = None, mu_s: float = MU_S, mu_k: float = MU_K,
                   mu_right: float | None = None, jaw_depth_m: float = JAW_DEPTH_M, mu_pp: float | None = None,
                   resolution: dict | None = None, keep_frames: bool = False,
                   ) -> tuple[Execution | MujocoExecution, Perturbation | None]:
    """Execute gripper states ``poses_m`` ``(n, 3)`` [m, m, rad] for the crease target ``c_m`` on a sheet of
    ``length_m`` planned for ``lgb_m`` on ``engine`` (:data:`ENGINES`, module docstring); returns the execution
    (its ``summary()`` the record) and the perturbation drawn (``None`` without a seed).

    ``width_m``: the planar sheet's width (needed there), the 3D sheet's full width (``None``: the referee's ribbon);
    ``seed``/``spread``: the draw (:func:`seeded_perturbation`; the 3D engine draws with ``mu_k = mu_s``);
    ``mu_right``: the 3D table's friction under the right half (without a seed); ``mu_pp``: the sheet's layers'
    friction on each other (config ``robot.mu_pp``; ``None``: no self-contact); ``resolution``: the planar
    sheet's (config ``experiments.resolution``, a null value the sheet's default); ``keep_frames``: keep the
    shapes for a side view (the planar execution's ``frames()``, the 3D one's ``side_frames()``).

    Raises ``ValueError`` for an unknown engine, a profile the 3D engine cannot mesh, ``mu_right`` with a seed or
    on the planar engine; the engines' :class:`~paperfold.referee.core.TrajectoryError` (and
    :class:`~paperfold.referee.core.InfeasibleTrajectory`) for a trajectory they refuse."""
    poses_m = np.asarray(poses_m, dtype=float).reshape(-1, 3)
    if engine == "mujoco":
        if profile != "uniform":
            raise ValueError(f"profile {profile!r}: the 3D engine meshes rectangles only (its strip referee)")
        if seed is not None and mu_right is not None:
            raise ValueError("a seed draws each half's friction around mu_s (MuJoCo's one coefficient): give no "
                             "mu_right")
        pert = None if seed is None else seeded_perturbation(seed, len(poses_m), mu_s, mu_s, spread)
        base = MujocoSettings().with_mu_pp(mu_pp)
        settings = base if width_m is None else width_settings(float(width_m), base)
        width = STRIP_WIDTH_M if width_m is None else float(width_m)
        ex = execute_mujoco(poses_m, float(c_m), float(length_m), width, float(lgb_m),
                            **({} if pert is not None else {"mu_s": mu_s, "mu_right": mu_right}),
                            jaw_depth_m=jaw_depth_m, keep_frames=keep_frames, settings=settings, perturbation=pert)
        return ex, pert
    if engine != "planar":
        raise ValueError(f"unknown engine {engine!r}; engines: {', '.join(ENGINES)}")
    if mu_right is not None:
        raise ValueError("mu_right: per-half table friction is the 3D engine's; the planar engine's halves get "
                         "their frictions from the seed's draw")
    if width_m is None:
        raise ValueError("the planar engine needs the sheet's width (width_m)")
    pert = None if seed is None else seeded_perturbation(seed, len(poses_m), mu_s, mu_k, spread)
    simulator = ({"keep_shapes": True} if keep_frames else {}) | ({"mu_pp": float(mu_pp)} if mu_pp is not None
                                                                  else {})
    resolution = {k: v for k, v in (resolution or {}).items() if v is not None}  # a null: the sheet's default
    ex = execute(poses_m, float(c_m), float(length_m), float(width_m), float(lgb_m), profile=profile, mu_s=mu_s,
                 mu_k=mu_k, perturbation=pert, resolution=resolution or None, simulator=simulator,
                 keep_simulators=keep_frames, jaw_depth_m=jaw_depth_m)
    return ex, pert
