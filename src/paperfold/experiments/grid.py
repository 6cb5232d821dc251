"""Trials of the simulated experiments (paper Sec. VI, docs/design.md section 7): one row per trial.

A **trial** executes one method's trajectory for one scenario on the simulated sheet with one drawn
perturbation (:func:`paperfold.referee.core.draw_perturbation`: friction per half, the sheet's true
``L_gb`` against the planner's, gripper jitter per waypoint). A scenario of the grid is a
:class:`~paperfold.planning.scenarios.Scenario` (:func:`~paperfold.planning.scenarios.experiment_scenario`:
a paper's, or a narrow strip's, which executes its paper's trajectories on its own width).

**Methods** are a registry (:data:`METHODS`): a :class:`Method` names the trajectory file it executes
(``{scenario}_intuitive.csv``, ``{scenario}_sota.csv``, the planner's ``{scenario}.csv``), any further inputs
it needs (the closed loop: the network) and a *runner*: a function ``runner(TrialInputs) -> dict`` returning
the fields of :data:`RESULT_FIELDS`. The three methods here run the trajectory open loop
(:func:`run_open_loop`). A closed-loop method is one more :func:`register_method` call from the module that
implements it, with a runner that drives the simulated robot step by step and returns the same fields; list
its module in :data:`PLUGIN_MODULES` so :func:`get_method` (and the Snakefile) can find it by name.

**Seeding**: trial ``k`` of scenario ``s`` draws from the seed :func:`trial_seed` ``(experiments.seed, s, k)``
-- not from the method -- so trial ``k`` of every method meets the same table (friction of each half) and the
same paper (true ``L_gb``); only the jitter's length follows the trajectory's number of waypoints. The seed
is recorded; :func:`paperfold.experiments.execution.execute_seeded` (``paperfold execute --trajectory ... --paper
... --seed <seed>``) repeats the trial's execution with the config's spreads.

**A failed baseline** (a header-only trajectory whose sidecar says ``"status": "failed"``) is a row with status
``no_trajectory``, NaN figures and the planner's reason, not a crash. An execution that follows every waypoint
to a fold is ``completed``; one that stops before the last waypoint (no equilibrium even with bisected steps) is a
row with status ``incomplete`` and the fold length of :func:`paperfold.referee.planar.execute.execute` (the edge put at
``C`` from where the sheet was left); one that ended without a fold (the sheet lifted off the table, its far edge
behind the grip, a top layer longer than the bottom one, or a controller that never started) has status
``no_fold``, NaN figures and the reason; a trajectory that puts the gripper's jaw below the table
(:func:`paperfold.referee.core.check_jaw`) has status ``infeasible`` and NaN figures; one that cannot start (the
flat sheet, a trajectory beyond the sheet's reach) has status ``error`` and NaN figures.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from paperfold.config import default_config
from paperfold.defaults import JAW_DEPTH_M, MU_K, MU_S
from paperfold.planning.scenarios import Scenario
from paperfold.provenance import atomic_path, dumps, file_sha256, read_sidecar
from paperfold.referee.core import (
    INFEASIBLE_PREFIX,
    STATUSES,
    InfeasibleTrajectory,
    Perturbation,
    TrajectoryError,
    draw_perturbation,
)
from paperfold.referee.planar.execute import execute, load_trajectory
from paperfold.rod.sheet_simulator import ExecutionError

__all__ = ["COLUMNS", "METHODS", "Method", "NUDGE_TAG", "OPTIONAL_FIELDS", "PLUGIN_MODULES", "RECHECKED",
           "RESULT_FIELDS", "TrialInputs", "TrialSettings", "get_method", "nudge_inputs", "register_method", "run_open_loop",
           "run_trial", "run_trials", "schema", "trial_seed", "write_shard"]

#: what a runner returns (the execution's figures; ``run_trial`` adds the rest of the row)
RESULT_FIELDS = ("fold_length_m", "fold_left_m", "fold_right_m", "sliding_m", "sliding_left_m", "sliding_right_m",
                 "spin_error_deg", "snap_events", "max_gripper_force_over_weight", "completed",
                 "completed_waypoints", "waypoints", "failure")
#: what a runner may add (a runner without them leaves the row's defaults): the execution's own status
#: (:attr:`paperfold.referee.planar.execute.Execution.status`), why there is no fold, and the snaps' largest and total
#: released energy over the sheet's weight [m] and largest jump [m]
OPTIONAL_FIELDS = {"status": None, "no_fold_reason": "", "snap_energy_max_m": math.nan,
                   "snap_energy_total_m": math.nan, "snap_jump_max_m": math.nan}

#: the row of one trial, in order, with its arrow type (trials.parquet's schema)
COLUMNS = {
    "scenario": "string", "paper": "string", "crease": "string", "C_m": "float64", "width_m": "float64",
    "method": "string", "trial": "int64", "seed": "int64",
    "mu_s_left": "float64", "mu_s_right": "float64", "mu_k_left": "float64", "mu_k_right": "float64",
    "lgb_plan_m": "float64", "lgb_scale": "float64", "jitter_rms_m": "float64", "jitter_rms_deg": "float64",
    "status": "string", "target_fold_length_m": "float64",
    "fold_length_m": "float64", "fold_error_m": "float64", "fold_left_m": "float64", "fold_right_m": "float64",
    "sliding_m": "float64", "sliding_left_m": "float64", "sliding_right_m": "float64",
    "spin_error_deg": "float64", "snap_events": "int64", "snap_energy_max_m": "float64",
    "snap_energy_total_m": "float64", "snap_jump_max_m": "float64", "max_gripper_force_over_weight": "float64",
    "completed": "bool", "completed_waypoints": "int64", "waypoints": "int64", "failure": "string",
    "no_fold_reason": "string",
    "sensitive": "bool", "nudged_status": "string", "nudged_fold_length_m": "float64",
    "cpu_seconds": "float64",
    "trajectory": "string", "trajectory_sha256": "string", "config_digest": "string", "code_version": "string",
}


@dataclass(frozen=True)
class TrialSettings:
    """What every trial of the grid shares (config ``experiments:``)."""

    seed: int = 0
    mu_s: float = MU_S
    mu_k: float = MU_K
    spread: dict = field(default_factory=dict)
    resolution: dict = field(default_factory=dict)
    simulator: dict = field(default_factory=dict)
    #: the gripper jaw's depth [m] (config robot.jaw.depth_m)
    jaw_depth_m: float = JAW_DEPTH_M
    #: the relative size of the nudge of every trial's inputs (config experiments.input_perturbation_rel,
    #: :func:`nudge_inputs`); 0: the nominal grid
    input_perturbation_rel: float = 0.0
    #: the nudge a trial of a :data:`RECHECKED` status is run again with (config experiments.sensitivity_rel,
    #: :func:`run_trial`); 0: no second run
    sensitivity_rel: float = 0.0

    @classmethod
    def from_config(cls, experiments: dict) -> TrialSettings:
        """From the ``experiments`` section (with ``jaw_depth_m`` and ``mu_pp`` of ``robot:``); an absent key is
        :func:`~paperfold.config.default_config`'s, an absent ``mu_pp`` no self-contact, a null resolution or
        simulator key the simulator's default."""
        e = dict(experiments)
        defaults = default_config()

        def _set(d):
            return {k: v for k, v in dict(d or {}).items() if v is not None}

        # the sheet's friction on itself (config robot.mu_pp) is a simulator setting
        simulator = _set(e.get("simulator")) | _set({"mu_pp": e.get("mu_pp")})
        return cls(int(e.get("seed", defaults.experiments.seed)), float(e.get("mu_s", defaults.experiments.mu_s)),
                   float(e.get("mu_k", defaults.experiments.mu_k)), dict(e.get("spread") or {}),
                   _set(e.get("resolution")), simulator, float(e.get("jaw_depth_m", defaults.robot.jaw.depth_m)),
                   float(e.get("input_perturbation_rel") or 0.0), float(e.get("sensitivity_rel") or 0.0))

    def perturbation(self, seed: int, n_waypoints: int) -> Perturbation:
        """The perturbation of the trial with ``seed`` (:func:`~paperfold.referee.core.draw_perturbation` around
        this table's friction with these spreads)."""
        return draw_perturbation(np.random.default_rng(seed), n_waypoints, self.mu_s, self.mu_k, self.spread or None)


@dataclass
class TrialInputs:
    """Everything a runner gets: the scenario, the trajectory (``poses`` ``(n, 3)`` [m, m, rad] and its sidecar
    ``meta``; ``None`` never reaches a runner), the drawn perturbation, the settings, the method's further input
    files (``extra``) and the whole config (``config``, for a method with settings of its own)."""

    scenario: Scenario
    method: str
    trial: int
    poses: np.ndarray
    meta: dict
    perturbation: Perturbation
    settings: TrialSettings
    extra: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    @property
    def lgb_plan_m(self) -> float:
        """The ``L_gb`` the trajectory was made for (its sidecar's; the sheet's true one differs by the
        perturbation's ``lgb_scale``)."""
        return float(self.meta["scenario"].get("lgb_m", self.scenario.lgb))

    @property
    def c_m(self) -> float:
        return float(self.meta["scenario"].get("C_m", self.scenario.c))


Runner = Callable[[TrialInputs], dict]


@dataclass(frozen=True)
class Method:
    """A method of the grid: its trajectory file (``{scenario}`` is the planned scenario's name) under
    ``results/trajectories/``, further inputs (name -> path, ``{scenario}`` filled in), and its runner.
    ``open_loop``: the runner executes the trajectory file as it is (the execution figures draw such methods).
    ``config_sections``: the config sections its runner reads from :attr:`TrialInputs.config` (the rule passes
    only those, so that another section's edit does not rerun this method's trials)."""

    name: str
    trajectory: str
    runner: Runner
    inputs: dict = field(default_factory=dict)
    description: str = ""
    open_loop: bool = False
    config_sections: tuple = ()

    def trajectory_path(self, plan_scenario: str, root: str | Path = "results/trajectories") -> Path:
        return Path(root) / self.trajectory.format(scenario=plan_scenario)

    def input_paths(self, plan_scenario: str) -> dict:
        return {k: v.format(scenario=plan_scenario) for k, v in self.inputs.items()}


#: the registered methods, by name
METHODS: dict[str, Method] = {}
#: methods implemented elsewhere: name -> the module whose import registers it (the online module's closed loop
#: goes here once it registers itself; the offline pipeline never imports it otherwise)
PLUGIN_MODULES: dict[str, str] = {"closed_loop": "paperfold.experiments.closed_loop",
                                  "sheet_closed": "paperfold.experiments.closed_loop"}


def register_method(method: Method, replace: bool = False) -> Method:
    """Add ``method`` to :data:`METHODS` (a second registration of a name is an error unless ``replace``)."""
    if method.name in METHODS and not replace and METHODS[method.name] != method:
        raise ValueError(f"method {method.name!r} is registered already")
    METHODS[method.name] = method
    return method


def get_method(name: str) -> Method:
    """The registered method ``name``, importing its plug-in module first if it has one."""
    if name not in METHODS and name in PLUGIN_MODULES:
        importlib.import_module(PLUGIN_MODULES[name])
    try:
        return METHODS[name]
    except KeyError:
        raise KeyError(f"unknown experiment method {name!r}; registered: {', '.join(sorted(METHODS))}"
                       + (f"; plug-ins: {', '.join(sorted(PLUGIN_MODULES))}" if PLUGIN_MODULES else "")) from None


def run_open_loop(inp: TrialInputs) -> dict:
    """The trajectory executed as it is (paperfold.referee.planar.execute.execute), both halves of the sheet."""
    sc = inp.scenario
    ex = execute(inp.poses, inp.c_m, sc.length, sc.width, inp.lgb_plan_m, profile=sc.profile,
                 mu_s=inp.settings.mu_s, mu_k=inp.settings.mu_k, perturbation=inp.perturbation,
                 resolution=inp.settings.resolution or None, simulator=inp.settings.simulator or None,
                 jaw_depth_m=inp.settings.jaw_depth_m)
    s = ex.summary()
    return {
        "fold_length_m": s["fold_length_m"], "fold_left_m": ex.left.fold_length_m,
        "fold_right_m": ex.right.fold_length_m, "sliding_m": s["sliding_m"], "sliding_left_m": ex.left.sliding_m,
        "sliding_right_m": ex.right.sliding_m, "spin_error_deg": s["spin_error_deg"],
        "snap_events": s["snap_events"], "max_gripper_force_over_weight": s["max_gripper_force_over_weight"],
        "completed": s["completed"], "completed_waypoints": s["completed_waypoints"], "waypoints": s["waypoints"],
        "failure": s["failure"], "status": s["status"], "no_fold_reason": s["no_fold_reason"] or "",
        "snap_energy_max_m": s["snap_energy_max_m"], "snap_energy_total_m": s["snap_energy_total_m"],
        "snap_jump_max_m": s["snap_jump_max_m"],
    }


register_method(Method("intuitive", "{scenario}_intuitive.csv", run_open_loop,
                       description="the half circle of radius C/2 (paper Sec. VI-B)", open_loop=True))
register_method(Method("sota", "{scenario}_sota.csv", run_open_loop,
                       description="Petrik et al.'s static heavy-elastica planner", open_loop=True))
register_method(Method("nfm_open", "{scenario}.csv", run_open_loop,
                       description="the neural-force-manifold plan, open loop", open_loop=True))
register_method(Method("sheet_open", "{scenario}_sheet.csv", run_open_loop,
                       description="the sheet planner's plan (paperfold.planning.sheet), open loop", open_loop=True))


def trial_seed(base_seed: int, scenario: str, trial: int) -> int:
    """The seed of trial ``trial`` of ``scenario``: from ``(base_seed, scenario, trial)`` only (not the method),
    stable across machines and Python runs (the scenario enters through SHA-256, not ``hash``); 63 bits."""
    tag = int.from_bytes(hashlib.sha256(scenario.encode()).digest()[:8], "little")
    ss = np.random.SeedSequence([int(base_seed), tag, int(trial)])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


#: the entropy that sets :func:`nudge_inputs`'s draw apart from the trial's perturbation (same seed, another stream)
NUDGE_TAG = 0x6E75646765


def nudge_inputs(rel: float, seed: int, poses: np.ndarray, perturbation: Perturbation,
                 scenario: Scenario) -> tuple[np.ndarray, Perturbation, Scenario]:
    """Every input of one trial's execution scaled by ``1 + rel * u``, each value with its own ``u`` drawn
    uniformly from ``[-1, 1]`` (the trial's ``seed`` with :data:`NUDGE_TAG`: the same nudge on every run and machine):
    the waypoints (``x``, ``z``, ``alpha`` of every pose), the drawn perturbation (each half's friction, ``mu_s`` and
    ``mu_k`` by one factor so that ``mu_k <= mu_s`` holds as drawn; the ``L_gb`` scale; every jitter value) and the
    sheet (its length and width). The crease target ``C`` is left as it is (the figure a fold is judged against).
    ``rel = 0`` returns the inputs unchanged."""
    if not rel:
        return poses, perturbation, scenario
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), NUDGE_TAG]))

    def nudge(a):
        a = np.asarray(a, dtype=float)
        return a * (1.0 + rel * rng.uniform(-1.0, 1.0, a.shape))

    p = perturbation
    half = nudge(np.ones(2))  # one factor per half for mu_s and mu_k: mu_k <= mu_s holds as drawn
    mu_s, mu_k, lgb_scale = np.multiply(p.mu_s, half), np.multiply(p.mu_k, half), float(nudge(p.lgb_scale))
    jitter_m = None if p.jitter_m is None else nudge(p.jitter_m)
    jitter_rad = None if p.jitter_rad is None else nudge(p.jitter_rad)
    poses = nudge(poses)
    length = float(nudge(scenario.length))
    width = None if scenario.width is None else float(nudge(scenario.width))
    pert = Perturbation((float(mu_s[0]), float(mu_s[1])), (float(mu_k[0]), float(mu_k[1])), lgb_scale, jitter_m,
                        jitter_rad)
    return poses, pert, dataclasses.replace(scenario, length=length, width=width)


def _nan_result(n_waypoints: int, failure: str) -> dict:
    nan = math.nan
    return {"fold_length_m": nan, "fold_left_m": nan, "fold_right_m": nan, "sliding_m": nan, "sliding_left_m": nan,
            "sliding_right_m": nan, "spin_error_deg": nan, "snap_events": 0, "max_gripper_force_over_weight": nan,
            "completed": False, "completed_waypoints": 0, "waypoints": n_waypoints, "failure": failure,
            "snap_energy_max_m": nan, "snap_energy_total_m": nan, "snap_jump_max_m": nan, "no_fold_reason": ""}


def _rms(a) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.sqrt(np.mean(a ** 2))) if a.size else 0.0


#: the statuses :func:`run_trial` checks against a nudge of the trial's inputs: an execution stopped short, where a
#: solver ran out of its budget (no equilibrium, no settling) or a controller out of its margin
RECHECKED = ("incomplete",)


def _outcome(m: Method, scenario: Scenario, trial: int, path: Path, seed: int, settings: TrialSettings,
             extra: dict | None, config: dict | None) -> tuple[dict, str, Perturbation, float | None]:
    """One execution of a trial: the runner's result, the trial's status, the perturbation it ran with and the
    ``L_gb`` its trajectory was planned for (None where there is no trajectory)."""
    try:
        poses, meta = load_trajectory(path)
    except TrajectoryError as e:
        meta = read_sidecar(path, ".json")
        reason = meta.get("reason") or meta.get("error") or str(e)
        return _nan_result(0, f"no trajectory: {reason}"), "no_trajectory", settings.perturbation(seed, 0), None
    pert = settings.perturbation(seed, len(poses))
    poses, pert, executed = nudge_inputs(settings.input_perturbation_rel, seed, poses, pert, scenario)
    inp = TrialInputs(executed, m.name, int(trial), poses, meta, pert, settings, dict(extra or {}), dict(config or {}))
    if abs(inp.c_m - scenario.c) > 1e-9:
        raise ValueError(f"{path}: planned for C = {inp.c_m} m, but scenario {scenario.name} folds at "
                         f"{scenario.c} m")
    try:
        res = m.runner(inp)
    except InfeasibleTrajectory as e:  # refused before anything moved
        return _nan_result(len(poses), str(e)), "infeasible", pert, inp.lgb_plan_m
    except (TrajectoryError, ExecutionError, ValueError) as e:
        return _nan_result(len(poses), f"{type(e).__name__}: {e}"), "error", pert, inp.lgb_plan_m
    missing = [k for k in RESULT_FIELDS if k not in res]
    if missing:
        raise KeyError(f"method {m.name!r}'s runner returned no {missing}")
    if res.get("status") in STATUSES:
        status = res["status"]
    elif INFEASIBLE_PREFIX in str(res.get("failure") or ""):  # a controller stopped by the jaw's refusal
        status = "infeasible"
    elif np.isnan(res["fold_length_m"]):
        status = "no_fold"
    else:
        status = "completed" if res["completed"] else "incomplete"
    if status == "no_fold" and not res.get("no_fold_reason") and res.get("failure"):
        res = dict(res) | {"no_fold_reason": str(res["failure"])}
    return res, status, pert, inp.lgb_plan_m


def run_trial(scenario: Scenario, method: str | Method, trial: int, settings: TrialSettings,
              trajectory: str | Path | None = None, extra: dict | None = None, config: dict | None = None,
              config_digest: str = "", code_version: str = "") -> dict:
    """One trial's row (:data:`COLUMNS`). ``trajectory`` defaults to the method's file under
    ``results/trajectories``; ``extra`` the method's further inputs; ``config_digest``/``code_version`` are the
    provenance the row carries.

    A trial of a :data:`RECHECKED` status on the nominal grid is executed a second time with its inputs nudged by
    ``settings.sensitivity_rel`` (:func:`nudge_inputs`): ``sensitive`` says whether that run's status differs (the
    verdict is one of round-off), ``nudged_status`` and ``nudged_fold_length_m`` are its outcome; the row's figures
    and ``cpu_seconds`` stay the nominal run's. Any other trial has ``sensitive`` False and no nudged outcome
    (``grid_sensitivity`` nudges every trial)."""
    m = method if isinstance(method, Method) else get_method(method)
    path = Path(trajectory) if trajectory is not None else m.trajectory_path(scenario.plan)
    seed = trial_seed(settings.seed, scenario.name, trial)
    row = {"scenario": scenario.name, "paper": scenario.paper, "crease": scenario.crease, "C_m": scenario.c,
           "width_m": scenario.width, "method": m.name, "trial": int(trial), "seed": seed,
           "lgb_plan_m": scenario.lgb, "target_fold_length_m": 0.5 * scenario.c,
           "trajectory": str(path), "trajectory_sha256": file_sha256(path) if path.is_file() else "",
           "config_digest": config_digest, "code_version": code_version}
    t0 = time.process_time()
    res, status, pert, lgb_plan = _outcome(m, scenario, trial, path, seed, settings, extra, config)
    cpu = time.process_time() - t0
    if lgb_plan is not None:
        row["lgb_plan_m"] = lgb_plan
    row |= {"sensitive": False, "nudged_status": "", "nudged_fold_length_m": math.nan}
    if status in RECHECKED and settings.sensitivity_rel > 0 and not settings.input_perturbation_rel:
        nudged = dataclasses.replace(settings, input_perturbation_rel=settings.sensitivity_rel, sensitivity_rel=0.0)
        res2, status2, _, _ = _outcome(m, scenario, trial, path, seed, nudged, extra, config)
        row |= {"sensitive": status2 != status, "nudged_status": status2,
                "nudged_fold_length_m": float(res2["fold_length_m"])}
    row |= {"mu_s_left": pert.mu_s[0], "mu_s_right": pert.mu_s[1], "mu_k_left": pert.mu_k[0],
            "mu_k_right": pert.mu_k[1], "lgb_scale": pert.lgb_scale,
            "jitter_rms_m": _rms(pert.jitter_m) if pert.jitter_m is not None and pert.jitter_m.size else 0.0,
            "jitter_rms_deg": float(np.degrees(_rms(pert.jitter_rad))) if pert.jitter_rad is not None else 0.0}
    row |= {k: res[k] for k in RESULT_FIELDS}
    row |= {k: res.get(k, v) for k, v in OPTIONAL_FIELDS.items() if k != "status"}
    row["no_fold_reason"] = str(row["no_fold_reason"] or "")
    row["status"] = status
    row["fold_error_m"] = float(res["fold_length_m"]) - row["target_fold_length_m"]
    row["failure"] = "" if res["failure"] is None else str(res["failure"])
    row["cpu_seconds"] = cpu
    return {k: _plain(row[k]) for k in COLUMNS}


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


def run_trials(scenario: Scenario, method: str, trials: int, settings: TrialSettings,
               trajectory: str | Path | None = None, extra: dict | None = None, config: dict | None = None,
               config_digest: str = "", code_version: str = "", log=print) -> list[dict]:
    """Trials ``0 .. trials-1`` of one scenario and method (one job of the grid), a progress line per trial."""
    rows = []
    t0 = time.perf_counter()
    for k in range(trials):
        r = run_trial(scenario, method, k, settings, trajectory, extra, config, config_digest, code_version)
        rows.append(r)
        log(f"[{k + 1}/{trials}] {scenario.name} {method} trial {k}: {r['status']}, fold "
            f"{1e3 * r['fold_length_m']:.1f} mm (target {1e3 * r['target_fold_length_m']:.1f}), sliding "
            f"{1e3 * r['sliding_m']:.1f} mm, spin {r['spin_error_deg']:.2f} deg, {r['cpu_seconds']:.1f} CPU-s, "
            f"{time.perf_counter() - t0:.0f} s so far" + (f"; {r['failure']}" if r["failure"] else ""))
    return rows


def schema() -> pa.Schema:
    """The arrow schema of a trial's row (:data:`COLUMNS`)."""
    return pa.schema([(k, getattr(pa, {"float64": "float64", "int64": "int64", "bool": "bool_",
                                      "string": "string"}[t])()) for k, t in COLUMNS.items()])


def write_shard(rows: list[dict], path: str | Path, provenance: dict) -> None:
    """The rows as a parquet file of :func:`schema`, its provenance in the key-value metadata, written
    atomically (nothing half-written on failure)."""
    sch = schema()
    table = pa.Table.from_pylist(rows, schema=sch).replace_schema_metadata(
        {"paperfold.provenance": dumps(provenance)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
