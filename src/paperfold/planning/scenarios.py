"""Folding scenarios: a paper, a crease, and the trajectory the planner makes for them (docs/design.md section 4).

A scenario name is ``{paper}_{crease}``: ``crease`` is ``half`` (``C`` = the paper's length) or the crease
target ``C`` in metres (``A4_0.25``). :func:`plan_scenario` runs the planner of :mod:`paperfold.planning` on
the trained network (through a precomputed :class:`~paperfold.planning.tabulation.GridManifold` of it), takes
``alpha`` along the smoothed path from the network itself, re-dimensionalises with the paper's ``L_gb`` and
writes the trajectory file of :mod:`paperfold.trajectory`.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from paperfold.config import PlanningConfig, validate_section
from paperfold.defaults import PENALTY_LS_BAR
from paperfold.planning.planner import plan
from paperfold.planning.search import PlanningError
from paperfold.planning.tabulation import GridManifold, HeightPenalty, discretise
from paperfold.provenance import file_sha256, provenance_record, utc_now, verify_artifact, write_sidecar
from paperfold.rod.sheet import sheet_profile
from paperfold.trajectory import Trajectory, finish_plan, path_summary

__all__ = ["ScenarioError", "Scenario", "PlanningSettings", "DEFAULT_PENALTY_LS_BAR", "parse_crease",
           "split_scenario_name", "scenario", "experiment_scenario", "plan_scenario", "load_manifold_grid",
           "build_manifold_grid", "plan_lgb_sweep"]

#: the paper's l_s penalty threshold (docs/design.md section 4) where a paper sets none; 0 means no penalty region
DEFAULT_PENALTY_LS_BAR = PENALTY_LS_BAR


class ScenarioError(ValueError):
    """A scenario that cannot be planned: the message says what to change."""


@dataclass(frozen=True)
class Scenario:
    """A paper (length, ``L_gb``, penalty) and a crease target ``C`` [m], with start and goal [m], and the sheet
    it is folded on (``width`` [m]; a narrow strip of the paper: its own width and name).

    ``length_margin`` [m]: the flat part the plan keeps on the table; the planner stays where
    ``l̄_s <= ls_max_bar = (length - length_margin) / L_gb``. The plan is the paper's (:attr:`plan`,
    ``{paper}_{crease}``); the experiment grid executes it on the sheet (:attr:`name`, ``{strip}_{crease}`` for
    a strip, :func:`experiment_scenario`).
    """

    paper: str
    crease: str
    length: float
    lgb: float
    penalty_ls_bar: float
    c: float
    start: tuple[float, float]
    goal: tuple[float, float]
    length_margin: float = 0.0
    #: the sheet's width [m] (None: a paper given by its length and L_gb only)
    width: float | None = None
    #: a narrow strip's name (``A4n``, config ``experiments.narrow``): the paper's plan on a sheet that narrow
    strip: str | None = None
    #: the closed loop's camera height for this sheet [m] (a narrow strip's ``camera_height_m``; None: the config's)
    camera_height_m: float | None = None

    @property
    def ls_max_bar(self) -> float:
        """The largest suspended length the sheet allows, ``(l - margin) / L_gb``."""
        return (self.length - self.length_margin) / self.lgb

    @property
    def name(self) -> str:
        """``{paper}_{crease}``, or ``{strip}_{crease}`` for a narrow strip (``A4n_half``)."""
        return f"{self.strip or self.paper}_{self.crease}"

    @property
    def plan(self) -> str:
        """The scenario whose trajectories are executed: the paper's, ``{paper}_{crease}``."""
        return f"{self.paper}_{self.crease}"

    @property
    def profile(self) -> str:
        """The simulated sheet's width profile (:func:`paperfold.rod.sheet.sheet_profile`)."""
        return sheet_profile(self.paper)

    def as_dict(self) -> dict:
        """The planned scenario (what a trajectory's sidecar records under ``scenario``)."""
        return {"paper": self.paper, "crease": self.crease, "length_m": self.length, "lgb_m": self.lgb,
                "penalty_ls_bar": self.penalty_ls_bar, "C_m": self.c, "start_m": list(self.start),
                "goal_m": list(self.goal), "start_bar": [v / self.lgb for v in self.start],
                "goal_bar": [v / self.lgb for v in self.goal], "length_margin_m": self.length_margin,
                "ls_max_bar": self.ls_max_bar, "length_bar": self.length / self.lgb}


@dataclass(frozen=True)
class PlanningSettings:
    """config.yaml ``planning`` (validated, defaults filled in: :class:`paperfold.config.PlanningConfig`)."""

    delta_m: float
    start_m: tuple[float, float]
    goal_offset_m: tuple[float, float]
    n_points: int
    mu_s: float
    grid_spacing_bar: float
    search: str
    height_z_min_m: float
    height_weight: float
    length_margin_m: float
    snap_start: bool = False

    @classmethod
    def from_dict(cls, d: dict | None) -> PlanningSettings:
        p = validate_section(PlanningConfig, dict(d or {}), "planning")
        return cls(p.delta_m, p.start_m, p.goal_offset_m, p.n_points, p.mu_s, p.grid_spacing_bar, p.search,
                   p.height_penalty.z_min_m, p.height_penalty.weight, p.length_margin_m, p.snap_start)


def parse_crease(crease: str | float, length: float) -> tuple[str, float]:
    """``(label, C [m])`` of a crease given as ``half`` or a distance in metres."""
    if isinstance(crease, str) and crease.strip().lower() == "half":
        return "half", float(length)
    try:
        c = float(crease)
    except (TypeError, ValueError):
        raise ScenarioError(f"crease must be 'half' or a distance in metres, got {crease!r}") from None
    if not np.isfinite(c) or c <= 0:
        raise ScenarioError(f"crease target C must be a positive distance in metres, got {crease!r}")
    if c > length + 1e-12:
        raise ScenarioError(f"crease target C = {c} m is longer than the paper ({length} m); "
                            f"use at most {length} (or 'half')")
    label = crease.strip() if isinstance(crease, str) else f"{c:g}"
    return label, c


def split_scenario_name(name: str) -> tuple[str, str]:
    """``(paper, crease)`` of a scenario name ``{paper}_{crease}`` (``A4_half``, ``A4_0.25``)."""
    paper, sep, crease = name.partition("_")
    if not (sep and paper and crease):
        raise ScenarioError(f"a scenario is named {{paper}}_{{crease}} (A4_half, A4_0.25), got {name!r}")
    return paper, crease


def scenario(paper: str | None, crease: str | float, papers: dict | None = None,
             settings: PlanningSettings | None = None, *, lgb: float | None = None, length: float | None = None,
             penalty_ls_bar: float | None = None) -> Scenario:
    """Resolve a paper of the config (or one given by ``lgb`` and ``length``) and a crease.

    ``penalty_ls_bar``: the paper's ``l_s`` penalty threshold (overrides the config entry's
    ``penalty_ls_bar``); default :data:`DEFAULT_PENALTY_LS_BAR`; ``0`` means no penalty region.
    """
    settings = settings or PlanningSettings.from_dict(None)
    papers = papers or {}
    if paper is not None and (lgb is None or length is None):
        if paper not in papers:
            raise ScenarioError(f"unknown paper {paper!r}; the config has {sorted(papers)} "
                                "(or give --lgb and --length for another paper)")
        p = papers[paper]
        lgb = p["lgb"] if lgb is None else lgb
        length = p["length"] if length is None else length
        if penalty_ls_bar is None:
            penalty_ls_bar = p.get("penalty_ls_bar")
        start = tuple(map(float, p.get("start_m") or settings.start_m))
        width = p.get("width")
    else:
        if lgb is None or length is None:
            raise ScenarioError("give a paper of the config, or both --lgb and --length")
        start = settings.start_m
        width = None
    name = paper or "custom"
    for what, v in (("L_gb", lgb), ("length", length)):
        if not (v is not None and np.isfinite(float(v)) and float(v) > 0):
            raise ScenarioError(f"{what} must be a positive length in metres, got {v!r}")
    label, c = parse_crease(crease, float(length))
    goal = (c - settings.goal_offset_m[0], settings.goal_offset_m[1])
    if goal[0] <= start[0]:
        raise ScenarioError(f"crease target C = {c} m leaves no room: the goal x = {goal[0]:.4f} m is not beyond "
                            f"the start x = {start[0]:.4f} m")
    penalty = DEFAULT_PENALTY_LS_BAR if penalty_ls_bar is None else float(penalty_ls_bar)
    if not (np.isfinite(penalty) and penalty >= 0):
        raise ScenarioError(f"the l_s penalty threshold must be >= 0 (0: no penalty region), got {penalty_ls_bar!r}")
    margin = settings.length_margin_m
    if not (np.isfinite(margin) and 0 <= margin < float(length)):
        raise ScenarioError(f"planning.length_margin_m must lie in [0, the sheet's length {length} m), got {margin}")
    return Scenario(name, label, float(length), float(lgb), penalty, c, start, goal, float(margin),
                    None if width is None else float(width))


def experiment_scenario(name: str, papers: dict, narrow=(), settings: PlanningSettings | None = None) -> Scenario:
    """The scenario ``name`` of the experiment grid: ``{paper}_{crease}`` of ``papers``, or ``{strip}_{crease}``
    of a narrow strip of ``narrow`` (config ``experiments.narrow``: its paper's plan on its own width, with its
    camera height)."""
    strip, _, crease = name.partition("_")
    for n in narrow:
        n = dict(n)
        if n["name"] == strip:
            if str(n.get("crease", "half")) != crease:
                raise ScenarioError(f"{name}: strip {strip!r} is folded at {n.get('crease', 'half')!r}, not {crease!r}")
            cam = n.get("camera_height_m")
            return replace(scenario(n["paper"], crease, papers, settings), width=float(n["width"]), strip=strip,
                           camera_height_m=None if cam is None else float(cam))
    if strip not in papers:
        raise ScenarioError(f"{name}: no paper or narrow strip {strip!r} in the config")
    return scenario(strip, crease, papers, settings)


def build_manifold_grid(model, spacing: float, model_sha256: str | None = None):
    """The network tabulated over its workspace's bounding box (what the planner reads per cell)."""
    x0, x1, z0, z1 = model.workspace_outline().bounds
    h = float(spacing)
    bounds = (max(0.0, x0 - 2 * h), x1 + 2 * h, max(0.0, z0 - 2 * h), z1 + 2 * h)
    return GridManifold.from_function(model.predict, bounds, h, metadata={
        "model_sha256": model_sha256, "dataset_version": model.meta.get("dataset_version"), "spacing": h})


def load_manifold_grid(model, model_path, grid_path=None, spacing: float = 0.01, cache: bool = False):
    """The tabulated network from ``grid_path`` when it was made from this model file, else made now (and,
    with ``cache``, saved to ``grid_path`` with its sidecar for the next call; a read-only place is no error).

    A table changed since its sidecar recorded its hash is refused (:class:`~paperfold.provenance.ArtifactError`),
    not rebuilt over: a stored version that changed is a fault to report; a table without a sidecar is not checked.
    """
    sha = file_sha256(model_path)
    if grid_path is not None and Path(grid_path).exists():
        verify_artifact(grid_path)
        g = GridManifold.load(grid_path)
        if g.metadata.get("model_sha256") == sha and abs(g.metadata.get("spacing", -1) - spacing) < 1e-12:
            return g, sha
    g = build_manifold_grid(model, spacing, sha)
    if cache and grid_path is not None:
        try:  # the sidecar too: one left from the table this replaces would record another hash
            g.save(grid_path)
            write_sidecar(grid_path, {"model_sha256": sha, "spacing": spacing})
        except OSError:
            pass
    return g, sha


def _nearest_valid_start(grid, ws, sc: Scenario, settings: PlanningSettings, hp) -> list[float] | None:
    """The centre [m] of the valid cell nearest to the scenario's start, on the cells the planner uses."""
    cells = discretise(grid, ws, settings.delta_m / sc.lgb, penalty_ls_bar=sc.penalty_ls_bar, height_penalty=hp)
    c = cells.nearest_valid_cell(sc.start[0] / sc.lgb, sc.start[1] / sc.lgb)
    return None if c is None else [float(v) * sc.lgb for v in cells.centre(c)]


#: the code that plans a scenario (the plan stage's code version, recorded in the sidecar)
PLAN_CODE = ("paperfold.nfm.model", "paperfold.planning.scenarios", "paperfold.trajectory")


def plan_scenario(sc: Scenario, model, model_sha256: str, grid, settings: PlanningSettings, out=None, frame=None,
                  config: dict | None = None, inputs: tuple = ()):
    """Plan ``sc`` and (with ``out``) write its trajectory; returns ``(Trajectory, summary dict)``.

    ``grid`` is the :class:`GridManifold` of ``model`` (see :func:`load_manifold_grid`); ``alpha``,
    ``lambda`` and ``l_s`` along the smoothed path come from the network itself.
    """
    ws = model.workspace_outline()
    lgb = sc.lgb
    hp = None
    if settings.height_weight > 0 and settings.height_z_min_m > 0:
        hp = HeightPenalty(settings.height_z_min_m / lgb, settings.height_weight)
    t0 = time.perf_counter()
    snapped = None
    for attempt in (0, 1):
        try:
            res = plan(grid, ws, np.array(sc.start) / lgb, np.array(sc.goal) / lgb,
                       delta_bar=settings.delta_m / lgb, penalty_ls_bar=sc.penalty_ls_bar, n_points=settings.n_points,
                       height_penalty=hp, search=settings.search, ls_max_bar=sc.ls_max_bar)
            break
        except PlanningError as e:
            if attempt or not settings.snap_start or not str(e).startswith("start"):
                dist = getattr(e, "distance_bar", None)
                far = (f" (the nearest valid point is {1e3 * dist * lgb:.1f} mm away)"
                       if dist is not None and np.isfinite(dist) else "")
                raise ScenarioError(f"{sc.name} (L_gb = {lgb} m): {e}{far}") from None
            # the start depends on the trained network (its workspace and l_s): derived now, not frozen in config
            used = _nearest_valid_start(grid, ws, sc, settings, hp)
            if used is None:
                raise ScenarioError(f"{sc.name} (L_gb = {lgb} m): {e}") from None
            snapped = {"requested_m": list(sc.start), "used_m": used, "reason": str(e)}
            print(f"{sc.name}: start {sc.start} m is not valid on this network; planning from the nearest valid "
                  f"cell centre ({used[0]:.4f}, {used[1]:.4f}) m (planning.snap_start)", file=sys.stderr)
            sc = replace(sc, start=tuple(used))
    t1 = time.perf_counter()
    net = model.predict(res.x_bar, res.z_bar)
    t2 = time.perf_counter()
    traj = Trajectory(res.x_bar, res.z_bar, net["alpha"], lgb, lam=net["lambda"], ls_bar=net["ls_bar"])
    summary = path_summary(traj, sc.as_dict(), "nfm", settings.mu_s, t1 - t0, valid_until=res.valid_until)
    n = len(res.x_bar)
    outside = n - 1 - res.valid_until
    summary["length_limit"] = {
        "ls_max_bar": sc.ls_max_bar, "length_bar": sc.length / lgb, "margin_m": sc.length_margin,
        "goal_in_model": res.goal_in_model,
        "model_end_m": [float(res.model_end[0] * lgb), float(res.model_end[1] * lgb)],
        "outside_points": int(outside),
        "note": None if res.goal_in_model else (
            f"the goal needs l_s_bar > {sc.ls_max_bar:.3f} (the sheet, {sc.length / lgb:.3f} L_gb, less a "
            f"{sc.length_margin} m flat part): planned to the valid point nearest the goal, "
            f"{1e3 * np.hypot(*(np.array(sc.goal) - res.model_end * lgb)):.1f} mm from it; points "
            f"{res.valid_until + 1}..{n - 1} are a straight final segment outside the model"),
    }
    if not res.goal_in_model:
        print(f"paperfold plan: warning: {sc.name}: {summary['length_limit']['note']}", file=sys.stderr)
    summary.update(
        cost=float(res.cost),  # the grid path's, as the search minimised it
        network_alpha_seconds=t2 - t1,
        timings=res.timings,
        delta_bar=settings.delta_m / lgb,
        grid_cells=int(np.prod(res.grid.shape)),
        valid_cells=int(res.grid.valid.sum()),
        smoothing=res.smoothing,
        start_snapped=snapped,
        provenance={"model_sha256": model_sha256, "dataset_version": model.meta.get("dataset_version"),
                    "grid_manifold": grid.metadata,
                    # the scenario is in what the version keys on: one config makes many trajectories
                    **provenance_record({"scenario": sc.name, **(config or {})}, inputs=inputs, code=PLAN_CODE,
                                        kind="trajectory"),
                    "created_utc": utc_now()},
    )
    return finish_plan(traj, summary, out, frame)



def plan_lgb_sweep(paper: str, crease: str, lgbs, papers: dict, settings: PlanningSettings, model, model_sha256: str,
                   grid) -> tuple[list, Scenario]:
    """Paper Fig. 5(d): the paper ``paper`` of the config (its length and start) with several ``L_gb``, one plan
    each between the same real start and goal. Returns ``([(lgb, Trajectory or None, error or None)], the
    scenario of the last L_gb)``; a scenario that cannot be planned gives its error message instead."""
    results = []
    sc = None
    for lgb in lgbs:
        sc = scenario(paper, crease, papers, settings, lgb=float(lgb), length=float(papers[paper]["length"]))
        try:
            traj, _ = plan_scenario(sc, model, model_sha256, grid, settings)
            results.append((float(lgb), traj, None))
        except ScenarioError as e:
            print("no plan:", e)
            results.append((float(lgb), None, str(e)))
    return results, sc
