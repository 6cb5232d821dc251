"""The closed-loop method of the experiment grid: :func:`paperfold.online.trial.fold_trial` as a
runner of :mod:`paperfold.experiments.grid`.

Importing this module registers ``closed_loop`` and ``sheet_closed`` (``paperfold.experiments.grid.PLUGIN_MODULES``
names it for both, so the grid imports it only when a config lists one of them; the offline pipeline never does).
A ``closed_loop`` trial executes the planner's trajectory ``{scenario}.csv`` with the MPC of Algorithm 2 on the
simulated robot and camera, with trial ``k``'s perturbation -- the same friction per half, true ``L_gb`` and
gripper jitter that trial ``k`` of every other method meets. The network and its tabulation (the method's
``grid`` input, at the config's ``planning.grid_spacing_bar``) are loaded once per process and ``L_gb`` (one grid
job runs one scenario's trials).

A narrow strip (``experiments.narrow``) names its own ``camera_height_m`` (0.45 m by default): at the default
0.6 m a 2.5 cm strip is 25 px wide, below the 32 px perception needs between the two far corners, so the
camera is brought closer, as one would on the bench. A calibrated camera (``online.camera.calibration``) is
used as calibrated for every scenario. A ``sheet_closed`` trial runs the same loop on the sheet planner's
``{scenario}_sheet.csv`` with the sheet objective's replans (:func:`run_sheet_closed`).
"""

from __future__ import annotations

from paperfold.config import default_config
from paperfold.defaults import PENALTY_LS_BAR
from paperfold.experiments.grid import OPTIONAL_FIELDS, RESULT_FIELDS, Method, TrialInputs, register_method
from paperfold.online.mpc import OnlineManifold
from paperfold.online.sheet_loop import SheetClosedLoop
from paperfold.online.trial import fold_trial
from paperfold.planning.scenarios import PlanningSettings
from paperfold.planning.sheet import SheetLimits, SheetManifold

__all__ = ["run_closed_loop", "run_sheet_closed"]

_MANIFOLDS: dict = {}


def _manifold(model_path: str, lgb: float, penalty: float, grid_path: str | None, spacing: float):
    """The network and its tabulation ``grid_path`` (the method's input, used where it was made from this network
    at this spacing, else tabulated again), loaded once per process for one ``L_gb``."""
    key = (str(model_path), float(lgb), float(penalty), str(grid_path), float(spacing))
    if key not in _MANIFOLDS:
        _MANIFOLDS.clear()
        _MANIFOLDS[key] = OnlineManifold.load(model_path, lgb, penalty, grid_path, spacing)
    return _MANIFOLDS[key]


def _camera_config(config: dict, height_m: float | None) -> dict:
    """The strip's ``camera_height_m`` on the inline straight-down camera; a calibrated camera file
    (``online.camera.calibration``) is used as it was calibrated."""
    online = dict(config.get("online") or {})
    if height_m is None or (online.get("camera") or {}).get("calibration"):
        return config
    online["camera"] = dict(online.get("camera") or {}) | {"height_m": float(height_m)}
    return dict(config) | {"online": online}


def _row(out: dict) -> dict:
    """A trial's figures for the grid: the result fields, and the optional ones the execution gave (why there is
    no fold, the snaps' energies), but not the loop's own status word (the grid's row takes the execution's)."""
    return {k: out[k] for k in RESULT_FIELDS} | {k: out[k] for k in OPTIONAL_FIELDS if k != "status" and k in out}


def run_closed_loop(inp: TrialInputs) -> dict:
    """One closed-loop trial (the fields of :data:`paperfold.experiments.grid.RESULT_FIELDS`)."""
    sc = inp.scenario
    penalty = float(inp.meta["scenario"].get("penalty_ls_bar", PENALTY_LS_BAR))
    spacing = PlanningSettings.from_dict(inp.config.get("planning")).grid_spacing_bar
    manifold = _manifold(inp.extra["model"], inp.lgb_plan_m, penalty, inp.extra.get("grid"), spacing)
    config = _camera_config(dict(inp.config), sc.camera_height_m)
    out = fold_trial(inp.poses, inp.meta, {"length": sc.length, "width": sc.width}, manifold,
                     closed_loop=True, perturbation=inp.perturbation, config=config, seed=inp.trial,
                     profile=sc.profile, resolution=inp.settings.resolution or None,
                     simulator=inp.settings.simulator or None)
    return _row(out)


register_method(Method("closed_loop", "{scenario}.csv", run_closed_loop,
                       inputs={"model": "results/model/nfm.pt", "grid": "results/model/manifold_grid.npz"},
                       description="the neural-force-manifold plan with the camera in the loop (Algorithm 2)",
                       open_loop=False, config_sections=("online", "planning")))


def run_sheet_closed(inp: TrialInputs) -> dict:
    """The sheet planner's plan with the camera in the loop: Algorithm 2 on ``{scenario}_sheet.csv`` whose replans
    use the sheet objective on the sheet manifold's fields (:class:`paperfold.online.sheet_loop.SheetClosedLoop`), with
    the plan's own limits (its sidecar's)."""
    sc, meta = inp.scenario, inp.meta
    key = str(inp.extra["sheet_manifold"])
    if _SHEET_MANIFOLDS.get("path") != key:
        _SHEET_MANIFOLDS.clear()
        _SHEET_MANIFOLDS.update(path=key, sm=SheetManifold.load(key))
    sm = _SHEET_MANIFOLDS["sm"]
    lgb = inp.lgb_plan_m
    lim = meta["limits"]
    limits = SheetLimits(length_bar=float(lim["length_bar"]), ls_max_bar=float(lim["ls_max_bar"]),
                         kappa_max_bar=float("inf") if lim.get("kappa_bar_limit") is None
                         else float(lim["kappa_bar_limit"]),
                         jaw_depth_bar=float(lim["jaw_depth_m"]) / lgb,
                         jaw_clearance_bar=float(lim["jaw_clearance_m"]) / lgb)
    step_weight = float(((inp.config.get("planning") or {}).get("sheet") or {}).get(
        "step_weight", default_config().planning.sheet.step_weight))

    def controller(settings, perception):
        return SheetClosedLoop(sm, limits, lgb, int(meta["lift"]["points"]), settings, perception, step_weight)

    config = _camera_config(dict(inp.config), sc.camera_height_m)
    out = fold_trial(inp.poses, meta, {"length": sc.length, "width": sc.width}, None, closed_loop=True,
                     perturbation=inp.perturbation, config=config, seed=inp.trial, profile=sc.profile,
                     resolution=inp.settings.resolution or None, simulator=inp.settings.simulator or None,
                     controller=controller)
    return _row(out)


_SHEET_MANIFOLDS: dict = {}  # the sheet manifold's fields, loaded once per process

register_method(Method("sheet_closed", "{scenario}_sheet.csv", run_sheet_closed,
                       inputs={"sheet_manifold": "results/dataset/sheet_manifold.npz"},
                       description="the sheet planner's plan with the camera in the loop (Algorithm 2, N = 5, the "
                                   "sheet objective's replans)",
                       open_loop=False, config_sections=("online", "planning")))
