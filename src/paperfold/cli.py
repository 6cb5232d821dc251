"""The ``paperfold`` command line."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import paperfold
from paperfold.units import MU_K, MU_S, PENALTY_LS_BAR

__all__ = ["main"]

#: the `baseline` subcommand's methods (paperfold.baselines.run.METHODS; kept here so that parsing imports no SciPy)
BASELINE_METHODS = ("intuitive", "sota")


class CliError(Exception):
    """An error the user can act on: printed without a traceback, exit status 2. ``payload``: what ``--json``
    prints on stdout beside the message (a refused execution's status)."""

    def __init__(self, message: str, payload: dict | None = None):
        super().__init__(message)
        self.payload = payload


# -- option types: a bad value is an argparse error naming the option (exit status 2), before any work starts ----
def _float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return v


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def finite_float(text: str) -> float:
    """A finite number (no nan, no inf)."""
    return _float(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    v = _float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return v


def positive_length(what: str):
    """The type of an option giving a length [m]: a finite number > 0."""
    def length(text: str) -> float:
        v = _float(text)
        if not v > 0:
            raise argparse.ArgumentTypeError(f"{what} must be a positive length in metres, got {text}")
        return v

    length.__name__ = "positive_length"
    return length


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    v = _float(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def int_at_least(low: int):
    """The type of an integer option whose smallest allowed value is ``low``."""
    def at_least(text: str) -> int:
        v = _int(text)
        if v < low:
            what = {0: "a non-negative integer", 1: "a positive integer"}.get(low, f"an integer >= {low}")
            raise argparse.ArgumentTypeError(f"must be {what}, got {text}")
        return v

    at_least.__name__ = f"int_at_least_{low}"
    return at_least


non_negative_int = int_at_least(0)
positive_int = int_at_least(1)


def crease(text: str) -> str:
    """``half``, or the crease's distance C [m] from the gripped edge: a positive number."""
    if text != "half":
        try:
            positive_float(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"must be 'half' or a positive distance in metres, got {text!r}") from None
    return text


def input_file(what: str, hint: str = ""):
    """The type of an option naming a file to read: it must exist and be a file."""
    def existing(text: str) -> str:
        p = Path(text)
        if not text or not p.exists():
            raise argparse.ArgumentTypeError(f"no such {what} {text!r}" + (f" ({hint})" if hint else ""))
        if not p.is_file():
            raise argparse.ArgumentTypeError(f"{text!r} is not a file (a {what} is)")
        return text

    existing.__name__ = "input_file"
    return existing


def input_dir(what: str):
    """The type of an option naming a folder to read: it must exist and be a folder."""
    def existing(text: str) -> str:
        if not text or not Path(text).is_dir():
            raise argparse.ArgumentTypeError(f"no such {what} {text!r} (a folder that exists)")
        return text

    existing.__name__ = "input_dir"
    return existing


def output_path(directory: bool = False):
    """The type of an option naming a file (``directory``: a folder) to write: its parent folder exists, and it
    is not a folder (a file, for ``directory``). Nothing is created."""
    def writable(text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError("an empty path")
        p = Path(text)
        parent = p.resolve().parent
        if not parent.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: no such directory {parent}/ (its folder does not exist; "
                                             "create it first; nothing was run or written)")
        if directory and p.exists() and not p.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: exists and is not a folder")
        if not directory and p.is_dir():
            raise argparse.ArgumentTypeError(f"{text}: is a folder, not a file name")
        if not os.access(parent, os.W_OK):
            raise argparse.ArgumentTypeError(f"{text}: its folder {parent}/ is not writable")
        return text

    writable.__name__ = "output_dir" if directory else "output_file"
    return writable


def _lineage_target(text: str) -> str:
    """A trajectory CSV: a file, or a link into the store whose target is gone (lineage reports that)."""
    p = Path(text)
    if not text or not (p.exists() or p.is_symlink()):
        raise argparse.ArgumentTypeError(f"no such trajectory {text!r}")
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a trajectory CSV")
    return text


def _results_folder(text: str) -> str:
    """The results folder: a folder, or nothing yet (a clone that has run nothing uses no version)."""
    if not text or (Path(text).exists() and not Path(text).is_dir()):
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder")
    return text


#: not a string, so that argparse does not check it when the option is not given (the command says what is missing,
#: after what the user did give: a config error comes first)
DEFAULT_MODEL = Path("results/model/nfm.pt")
MODEL_FILE = input_file("model file", "train one: snakemake -j2 results/model/nfm.pt")
TRAJECTORY_FILE = input_file("trajectory file", "plan one: snakemake -j2 results/trajectories/A4_half.csv")
DEFAULT_SHEET_MANIFOLD = Path("results/dataset/sheet_manifold.npz")
SHEET_MANIFOLD_FILE = input_file("sheet manifold", "make one: snakemake -j2 results/dataset/sheet_manifold.npz")
LIFTOFF_FILE = input_file("lift-off library", "make one: snakemake -j2 results/planning/A4_liftoff.npz")
CONFIG_FILE = input_file("config file")


def _cmd_hang(args: argparse.Namespace) -> dict:
    from paperfold.rod.cantilever import solve_hanging_strip
    from paperfold.rod.statics import SolveError

    try:
        hs = solve_hanging_strip(args.lbar, args.n_edges, max_total_iter=args.max_iter)
    except SolveError as e:
        raise CliError(f"the hanging-strip solve failed: {e}") from None
    except ValueError as e:
        raise CliError(str(e)) from None
    eq = hs.equilibrium
    return {
        "lbar": args.lbar,
        "n_edges": args.n_edges,
        "eps": hs.drop_ratio,
        "tip_x_bar": float(hs.tip[0]),
        "tip_z_bar": float(hs.tip[1]),
        "converged": eq.converged,
        "residual_norm": eq.residual_norm,
        "iterations": eq.iterations,
    }


def _cmd_measure_lgb(args: argparse.Namespace) -> dict:
    from paperfold.lgb import MeasurementError, measure_lgb

    try:
        m = measure_lgb(args.length, args.drop, args.drop_uncertainty)
    except MeasurementError as e:
        raise CliError(str(e)) from None
    return m.as_dict()


def _cmd_simulate_point(args: argparse.Namespace) -> dict:
    from paperfold.manifold.dataset import load_sample_config
    from paperfold.manifold.sampling import PointError, simulate_point

    try:
        cfg = load_sample_config(args.config)
        st = simulate_point(args.x_bar, args.z_bar, cfg)
    except (PointError, ValueError) as e:
        raise CliError(str(e)) from None
    return {
        "x_bar": float(st.grip[0]),
        "z_bar": float(st.grip[1]),
        "lambda": st.lam,
        "alpha": st.alpha,
        "ls_bar": st.ls,
        "ft_bar": st.ft,
        "fn_bar": st.fn,
        "fx_bar": float(st.fc[0]),
        "converged": st.converged,
    }


def _cmd_verify(args: argparse.Namespace) -> dict:
    from paperfold.experiments.verification import verify_trajectory
    from paperfold.manifold.dataset import load_sample_config
    from paperfold.provenance import atomic_write_text, dumps

    model = _load_model(args.model)
    try:
        cfg = load_sample_config(args.config)
        jaw = _config_sections(args.config)["robot"]["jaw"]
        rep = verify_trajectory(args.trajectory, model, points=args.points, sample_config=cfg,
                                jaw=(float(jaw["depth_m"]), float(jaw["clearance_m"])))
    except (ValueError, KeyError) as e:
        raise CliError(f"{args.trajectory}: {e}") from None
    if args.out:
        atomic_write_text(args.out, dumps(rep))
    return rep


def _print_verify(out: dict) -> None:
    print(f"{out['scenario']} ({out.get('method')}): {out['status']}"
          + (f" ({out.get('reason')})" if out["status"] != "ok" else ""))
    if out["status"] != "ok":
        return
    print(f"  DER solved at {out['solved']} of {out['points']} points; {out['judged']} inside W and the model")
    for q, e in out["network_error"].items():
        if e["median"] is not None:
            print(f"  network {q:<6} error: median {e['median']:.3g}, worst {e['worst']:.3g} (row {e['worst_index']})")
    pa = out["path_alpha_error"]
    if pa["median"] is not None:
        print(f"  trajectory alpha error: median {pa['median']:.3g} rad, worst {pa['worst']:.3g} rad")
    dl = out["der_lambda"]
    if dl["max"] is not None:
        print(f"  DER lambda: max {dl['max']:.3g}, share above mu_s = {out['mu_s']}: "
              f"{100 * dl['share_above_mu_s']:.0f} %")
        print("  DER lambda profile (row: lambda): " + ", ".join(
            f"{i}: {'-' if v is None else f'{v:.3g}'}" for i, v in dl["profile"]))
    if out["sheet_length_bar"] is not None and out["der_ls_bar_max"] is not None:
        print(f"  DER l_s_bar max {out['der_ls_bar_max']:.3f} against the sheet's {out['sheet_length_bar']:.3f}"
              f" ({out['beyond_sheet']} points beyond it)")
    dd = out.get("der_demand") or {}
    if dd.get("max") is not None:
        print(f"  DER whole-sheet demand D: max {dd['max']:.3g}; profile (row: D): " + ", ".join(
            f"{i}: {'-' if v is None else f'{v:.3g}'}" for i, v in dd["profile"]))
    if out.get("der_kappa_bar_max") is not None:
        lim = out.get("kappa_bar_limit")
        print(f"  DER kappa_bar max {out['der_kappa_bar_max']:.3f}"
              + (f" against the bending limit {lim:.3f}" if lim is not None else " (no bending limit in the plan)"))
    if out.get("jaw"):
        j = out["jaw"]
        print(f"  jaw tip (depth {1e3 * j['depth_m']:g} mm): lowest {1e3 * j['min_tip_m']:.2f} mm above the table at "
              f"row {j['min_tip_index']}; {j['violations']} rows below it or within the clearance pointing down")
    for r in out["no_equilibrium"]:
        print(f"  row {r['index']}: no DER equilibrium: {r['reason']}")


def _load_model(path):
    from paperfold.nfm.model import NFM, CheckpointError

    try:
        return NFM.load(path)
    except CheckpointError as e:
        raise CliError(str(e)) from None


def _pt(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f})"


def _cmd_query(args: argparse.Namespace) -> dict:
    import numpy as np

    model = _load_model(args.model)
    if args.input is not None:
        if args.x_bar is not None or args.z_bar is not None:
            raise CliError("give either --x-bar/--z-bar or --input, not both")
        if args.output is None:
            raise CliError("--input needs --output (the CSV to write)")
        return _query_file(model, args.input, args.output)
    if args.x_bar is None or args.z_bar is None:
        raise CliError("give --x-bar and --z-bar (or --input points.csv --output preds.csv)")
    p = model.predict(np.array([args.x_bar]), np.array([args.z_bar]))
    raw = model.raw(np.array([args.x_bar]), np.array([args.z_bar]))[0]
    from paperfold.nfm.model import OUTPUTS

    return {
        "x_bar": args.x_bar, "z_bar": args.z_bar,
        "lambda": float(p["lambda"][0]), "alpha": float(p["alpha"][0]), "ls_bar": float(p["ls_bar"][0]),
        "fx_bar": float(p["fx_bar"][0]), "fn_bar": float(p["fn_bar"][0]),
        "in_workspace": bool(p["in_workspace"][0]),
        "raw": {k: float(v) for k, v in zip(OUTPUTS, raw)},
        "model": str(args.model), "dataset_version": model.meta.get("dataset_version"),
    }


def _query_file(model, inp, outp) -> dict:
    import numpy as np
    import pandas as pd

    from paperfold.provenance import atomic_path

    try:
        df = pd.read_csv(inp)
    except (OSError, ValueError) as e:
        raise CliError(f"--input {inp}: cannot read the CSV ({e})") from None
    missing = {"x_bar", "z_bar"} - set(df.columns)
    if missing:
        raise CliError(f"{inp}: needs columns x_bar,z_bar; missing {sorted(missing)} (has {list(df.columns)})")
    try:
        x = df["x_bar"].to_numpy(dtype=float)
        z = df["z_bar"].to_numpy(dtype=float)
    except ValueError as e:
        raise CliError(f"{inp}: x_bar/z_bar must be numbers ({e})") from None
    bad = ~(np.isfinite(x) & np.isfinite(z))
    if bad.any():
        raise CliError(f"{inp}: {bad.sum()} rows with non-finite x_bar/z_bar (first at data row "
                       f"{int(np.flatnonzero(bad)[0]) + 1})")
    p = model.predict(x, z)
    for k in ("lambda", "alpha", "ls_bar", "psi", "fx_bar", "fn_bar", "in_workspace"):
        df[k] = p[k]
    with atomic_path(outp) as tmp:
        df.to_csv(tmp, index=False)
    return {"points": int(len(df)), "outside_workspace": int((~p["in_workspace"]).sum()), "output": str(outp)}


def _config_sections(path) -> dict:
    """papers/planning/robot/online of a config file (default ./config.yaml, else the defaults), validated by
    :func:`paperfold.config.load_config` as the Snakefile validates it."""
    from paperfold.config import ConfigError, load_config

    if path is None and Path("config.yaml").is_file():
        path = "config.yaml"
    try:
        cfg = load_config(path).as_dict()
    except ConfigError as e:
        raise CliError(str(e)) from None
    return {k: cfg[k] for k in ("papers", "planning", "robot", "online")}


def _scenario_args(args):
    from paperfold.planning.scenarios import PlanningSettings, ScenarioError, scenario

    cfg = _config_sections(args.config)
    settings = PlanningSettings.from_dict(cfg["planning"])
    if args.paper is None and (args.lgb is None or args.length is None):
        raise CliError("give --paper NAME, or --lgb and --length for a paper not in the config")
    try:
        sc = scenario(args.paper, args.crease, cfg["papers"], settings, lgb=args.lgb, length=args.length,
                      penalty_ls_bar=args.penalty_ls_bar)
    except ScenarioError as e:
        raise CliError(str(e)) from None
    return sc, settings, cfg


def _plan_json(summary: dict) -> dict:
    keys = ("points", "cost", "max_lambda", "plan_seconds", "start", "goal", "out")
    return {k: summary.get(k) for k in keys} | {k: v for k, v in summary.items() if k not in keys}


def _cmd_plan_sheet(args: argparse.Namespace, sc, settings, cfg) -> dict:
    from paperfold.planning.scenarios import ScenarioError
    from paperfold.planning.sheet import SheetManifold, plan_sheet_scenario
    from paperfold.trajectory import RobotFrame

    path = Path(args.sheet_manifold if args.sheet_manifold is not None else DEFAULT_SHEET_MANIFOLD)
    if not path.is_file():
        raise CliError(f"no sheet manifold {str(path)!r} (make one: snakemake -j2 {DEFAULT_SHEET_MANIFOLD})")
    try:
        sm = SheetManifold.load(path)
    except (OSError, ValueError, KeyError) as e:
        raise CliError(f"{path}: not a sheet manifold ({e})") from None
    paper = cfg["papers"].get(args.paper) if args.paper is not None and args.lgb is None else None
    lib_path = args.liftoff
    if lib_path is None and paper is not None and Path(f"results/planning/{args.paper}_liftoff.npz").is_file():
        lib_path = f"results/planning/{args.paper}_liftoff.npz"
    library = None
    if lib_path is not None:
        from paperfold.planning.liftoff import LiftoffLibrary

        try:
            library = LiftoffLibrary.load(lib_path)
        except (OSError, ValueError, KeyError) as e:
            raise CliError(f"--liftoff {lib_path}: not a lift-off library ({e})") from None
    else:
        print("paperfold plan: no lift-off library (--liftoff; snakemake -j2 results/planning/"
              f"{args.paper or 'PAPER'}_liftoff.npz): departures from the lift curve only, no flips or stand-ups",
              file=sys.stderr)
    try:
        _, summary = plan_sheet_scenario(sc, sm, settings, cfg["planning"]["sheet"], paper, cfg["robot"]["jaw"],
                                         out=args.out, frame=RobotFrame.from_dict(cfg["robot"]), config=cfg,
                                         inputs=(str(path),) + (() if lib_path is None else (str(lib_path),)),
                                         library=library)
    except ScenarioError as e:
        raise CliError(str(e)) from None
    summary.setdefault("out", None)
    summary.pop("demand", None)  # per point: in the sidecar
    return _plan_json(summary)


def _cmd_plan(args: argparse.Namespace) -> dict:
    from paperfold.planning.scenarios import ScenarioError, load_manifold_grid, plan_scenario
    from paperfold.trajectory import RobotFrame

    sc, settings, cfg = _scenario_args(args)
    if args.objective == "sheet":
        return _cmd_plan_sheet(args, sc, settings, cfg)
    model = _load_model(args.model)
    grid_path = args.grid if args.grid is not None else Path(args.model).with_name("manifold_grid.npz")
    grid, sha = load_manifold_grid(model, args.model, grid_path, settings.grid_spacing_bar, cache=True)
    try:
        _, summary = plan_scenario(sc, model, sha, grid, settings, out=args.out,
                                   frame=RobotFrame.from_dict(cfg["robot"]), config=cfg)
    except ScenarioError as e:
        raise CliError(str(e)) from None
    summary.setdefault("out", None)
    return _plan_json(summary)


def _cmd_baseline(args: argparse.Namespace) -> dict:
    from paperfold.baselines.run import run_baseline
    from paperfold.rod.elastica import BaselineError
    from paperfold.trajectory import RobotFrame

    sc, settings, cfg = _scenario_args(args)
    try:
        summary = run_baseline(sc, args.method, mu_s=settings.mu_s, out=args.out,
                               frame=RobotFrame.from_dict(cfg["robot"]), config=cfg)
    except BaselineError as e:
        raise CliError(f"the {args.method} baseline cannot fold {sc.name} (C = {sc.c} m, L_gb = {sc.lgb} m): "
                       f"{e}") from None
    return _plan_json(summary)


def _cmd_execute(args: argparse.Namespace) -> dict:
    import numpy as np

    from paperfold.referee.planar.execute import (
        InfeasibleTrajectory,
        TrajectoryError,
        draw_perturbation,
        execute,
        load_trajectory,
    )
    from paperfold.rod.sheet import sheet_profile
    from paperfold.rod.sheet_simulator import ExecutionError

    cfg = _config_sections(args.config)
    jaw_depth = float(cfg["robot"]["jaw"]["depth_m"])
    mu_pp = cfg["robot"].get("mu_pp")  # the sheet on itself (None: no self-contact)
    if args.paper not in cfg["papers"]:
        raise CliError(f"unknown paper {args.paper!r}; known papers: {', '.join(sorted(cfg['papers']))}")
    entry = cfg["papers"][args.paper]
    try:
        poses, meta = load_trajectory(args.trajectory)
    except TrajectoryError as e:
        raise CliError(str(e)) from None
    sc = meta["scenario"]
    if sc.get("paper") not in (None, args.paper):
        print(f"paperfold execute: warning: {args.trajectory} was planned for paper {sc['paper']!r}, executing on "
              f"{args.paper!r}", file=sys.stderr)
    if args.mu_k > args.mu_s:
        raise CliError(f"--mu-k {args.mu_k} exceeds --mu-s {args.mu_s} (kinetic friction above static)")
    anim = None
    if args.animation is not None:  # its folder is checked by the option's type
        anim = Path(args.animation)
        if anim.suffix.lower() != ".gif":
            raise CliError(f"--animation {anim}: the animation is a GIF; give a path ending in .gif")
    profile = sheet_profile(args.paper)
    pert = None
    if args.seed is not None:  # a trial's draw; MuJoCo's contact has one coefficient, --mu-s
        pert = draw_perturbation(np.random.default_rng(args.seed), len(poses), args.mu_s,
                                 args.mu_s if args.engine == "mujoco" else args.mu_k)
    if args.engine == "mujoco":
        return _execute_mujoco(args, poses, sc, entry, jaw_depth, anim, profile, mu_pp, pert)
    if args.mu_right is not None:
        raise CliError("--mu-right: per-half table friction is the 3D engine's (--engine mujoco); the planar "
                       "engine's halves get their frictions from --seed's draw")
    width = float(entry["width"]) if args.width is None else float(args.width)
    try:
        ex = execute(poses, float(sc["C_m"]), float(entry["length"]), width, float(sc["lgb_m"]),
                     profile=profile, mu_s=args.mu_s, mu_k=args.mu_k, perturbation=pert,
                     simulator=({"keep_shapes": True} if anim else {}) | ({"mu_pp": float(mu_pp)} if mu_pp is not None
                                                                          else {}),
                     keep_simulators=anim is not None, jaw_depth_m=jaw_depth)
    except InfeasibleTrajectory as e:  # refused before anything moved: exit 2, with the status for --json
        raise CliError(str(e), {"status": "infeasible", "failure": str(e), "waypoint": e.waypoint,
                                "pose": list(e.pose), "jaw_tip_below_table_m": e.depth_m,
                                "jaw_depth_m": jaw_depth, "trajectory": str(args.trajectory),
                                "paper": args.paper}) from None
    except (TrajectoryError, ExecutionError, ValueError) as e:
        raise CliError(str(e), {"status": "error", "failure": str(e), "trajectory": str(args.trajectory),
                                "paper": args.paper}) from None
    out = ex.summary()
    out |= {"trajectory": str(args.trajectory), "paper": args.paper, "mu_s": args.mu_s, "mu_k": args.mu_k,
            "seed": args.seed, "width_m": width, "jaw_depth_m": jaw_depth, "mu_pp": mu_pp}
    if anim is not None:
        from paperfold.figures.experiments import write_animation

        n = write_animation(ex.frames(), anim, title=f"{Path(args.trajectory).name} on {args.paper}"
                                                + ("" if pert is None else f" (seed {args.seed}, left half)"))
        out |= {"animation": str(anim), "animation_frames": n}
    return out


def _execute_mujoco(args: argparse.Namespace, poses, sc: dict, entry: dict, jaw_depth: float, anim,
                    profile: str, mu_pp: float | None, pert=None) -> dict:
    """``paperfold execute --engine mujoco``: the trajectory on the 3D shell sheet (docs/referee3d.md): the
    referee's ribbon for a rectangle (its width cancels), or with ``--width`` the full-width sheet of the width
    study (:func:`paperfold.referee.mujoco.width.width_settings`); one friction coefficient (``--mu-s``, ``--mu-right``
    for the right half), or ``--seed``'s draw of a trial (the planar engine's and the grid's: each half's
    friction, the true ``L_gb``, the jitter); the layers' friction on each other ``mu_pp`` (config
    ``robot.mu_pp``; null: no self-contact). ``pert``: ``--seed``'s draw."""
    from paperfold.referee.mujoco import STRIP_WIDTH_M, MujocoSettings, execute_mujoco
    from paperfold.referee.mujoco.width import width_settings
    from paperfold.referee.planar.execute import InfeasibleTrajectory, TrajectoryError

    if profile != "uniform":
        raise CliError(f"paper {args.paper!r}: the 3D engine meshes rectangles only (its strip referee)")
    if args.seed is not None and args.mu_right is not None:
        raise CliError("--seed draws each half's friction around --mu-s (MuJoCo's one coefficient; --mu-k is not "
                       "used): give no --mu-right")
    base = MujocoSettings(selfcollide=mu_pp is not None, mu_pp=0.0 if mu_pp is None else float(mu_pp))
    try:
        settings = base if args.width is None else width_settings(float(args.width), base)
    except ValueError as e:
        raise CliError(f"--width {args.width}: {e}") from None
    width = STRIP_WIDTH_M if args.width is None else float(args.width)
    try:
        ex = execute_mujoco(poses, float(sc["C_m"]), float(entry["length"]), width, float(sc["lgb_m"]),
                            **({} if pert is not None else {"mu_s": args.mu_s, "mu_right": args.mu_right}),
                            jaw_depth_m=jaw_depth, keep_frames=anim is not None, settings=settings,
                            perturbation=pert)
    except InfeasibleTrajectory as e:
        raise CliError(str(e), {"status": "infeasible", "failure": str(e), "waypoint": e.waypoint,
                                "pose": list(e.pose), "jaw_tip_below_table_m": e.depth_m, "engine": "mujoco",
                                "jaw_depth_m": jaw_depth, "trajectory": str(args.trajectory),
                                "paper": args.paper}) from None
    except (TrajectoryError, ValueError) as e:
        raise CliError(str(e), {"status": "error", "failure": str(e), "trajectory": str(args.trajectory),
                                "paper": args.paper, "engine": "mujoco"}) from None
    mu_left, mu_right = ((args.mu_s, args.mu_s if args.mu_right is None else args.mu_right) if pert is None
                         else pert.mu_s)
    out = ex.summary() | {"trajectory": str(args.trajectory), "paper": args.paper, "mu_s": mu_left,
                          "mu_right": mu_right, "seed": args.seed, "width_m": width, "jaw_depth_m": jaw_depth,
                          "mu_pp": mu_pp}
    if anim is not None:  # matplotlib's side view of the ribbon (MuJoCo's renderer needs an OpenGL context)
        from paperfold.figures.experiments import write_animation

        n = write_animation(ex.side_frames(), anim, title=f"{Path(args.trajectory).name} on {args.paper} (3D)")
        out |= {"animation": str(anim), "animation_frames": n}
    return out


def _cmd_fold(args: argparse.Namespace) -> dict:
    import numpy as np

    from paperfold.online.trial import fold_trial
    from paperfold.referee.planar.execute import Perturbation, TrajectoryError, draw_perturbation, load_trajectory
    from paperfold.rod.sheet import sheet_profile

    cfg = _config_sections(args.config)
    papers = cfg.get("papers", {})
    if args.paper not in papers:
        raise CliError(f"unknown paper {args.paper!r}; known papers: {', '.join(sorted(papers))}")
    # the output paths were checked by the options' types, before anything runs: a bad one writes nothing
    frames = None if args.frames is None else Path(args.frames)
    gif = None if args.animation is None else Path(args.animation)
    traj = Path(args.trajectory or f"results/trajectories/{args.paper}_{args.crease}.csv")
    if not Path(args.model).is_file():  # the default's: a --model given was checked by its type
        raise CliError(f"{args.model}: no trained network (snakemake -j2 {args.model})")
    try:
        poses, meta = load_trajectory(traj)
    except TrajectoryError as e:
        raise CliError(f"{e} (plan it first: snakemake -j2 {traj})") from None
    if args.mu_k is None:
        args.mu_k = args.mu_s
    if not (0 <= args.mu_k <= args.mu_s):
        raise CliError(f"need 0 <= --mu-k <= --mu-s, got mu_s = {args.mu_s}, mu_k = {args.mu_k}")
    if args.seed is not None:  # a trial's draw, gripper jitter included (as `paperfold execute --seed`)
        pert = draw_perturbation(np.random.default_rng(args.seed), len(poses), args.mu_s, args.mu_k)
    else:
        pert = Perturbation((args.mu_s, args.mu_s), (args.mu_k, args.mu_k))
    try:
        out = fold_trial(poses, meta, papers[args.paper], args.model, closed_loop=not args.open_loop,
                         perturbation=pert, config=cfg, seed=args.seed or 0, frames_dir=frames, animation=gif,
                         profile=sheet_profile(args.paper))
    except ValueError as e:
        raise CliError(str(e)) from None
    return {"paper": args.paper, "crease": args.crease, **out, "seed": args.seed, "mu_s": args.mu_s,
            "mu_k": args.mu_k, "trajectory": str(traj)}



def _read_image(path: str, what: str):
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise CliError(f"{what} {path}: not an image OpenCV can read")
    return img


def _cmd_calibrate_camera(args: argparse.Namespace) -> dict:
    from paperfold.online.charuco import Board, CalibrationError, calibrate, read_intrinsics, write_camera

    try:
        board = Board(Board.parse_squares(args.board), args.square_m, args.marker_m, args.dictionary)
        intr = None if args.intrinsics is None else read_intrinsics(args.intrinsics)
        images = [_read_image(p, "--images") for p in args.images]
        cal = calibrate(images, board, tuple(args.board_origin_m), intr, names=list(args.images),
                        max_error_px=args.max_error_px)
    except CalibrationError as e:
        raise CliError(str(e)) from None
    settings = {"board": list(board.squares), "square_m": board.square_m, "marker_m": board.marker_m,
                "dictionary": board.dictionary, "board_origin_m": list(args.board_origin_m),
                "images": [str(p) for p in args.images], "max_error_px": args.max_error_px,
                "intrinsics": None if args.intrinsics is None else str(args.intrinsics)}
    inputs = list(args.images) + ([] if args.intrinsics is None else [args.intrinsics])
    body = write_camera(args.out, cal, settings, inputs)
    return {"out": str(args.out), "reprojection_error_px": cal.reprojection_error_px,
            "pose_reprojection_error_px": cal.pose_reprojection_error_px, "height_m": cal.height_m,
            "tilt_deg": cal.tilt_deg, "centre_m": body["pose"]["centre_m"], "corners_per_view": list(cal.corners),
            "intrinsics_estimated": args.intrinsics is None, "resolution": body["resolution"]}


def _cmd_measure(args: argparse.Namespace) -> dict:
    from paperfold.online.charuco import CalibrationError, read_camera
    from paperfold.online.perception import PerceptionError, PerceptionSettings, measure

    try:
        model = read_camera(args.camera)
    except CalibrationError as e:
        raise CliError(str(e)) from None
    cfg = _config_sections(args.config)
    settings = PerceptionSettings.from_config(cfg["online"], args.far_end)
    k = model.intrinsics
    out = {"image": str(args.image), "camera": str(args.camera), "reference": args.reference,
           "far_end": args.far_end}
    seen = {}
    for what, path in (("--image", args.image), ("--reference", args.reference)):
        if path is None:
            continue
        img = _read_image(path, what)
        if img.shape[:2] != (k.height, k.width):
            raise CliError(f"{what} {path}: {img.shape[1]} x {img.shape[0]} px, but the camera {args.camera} is "
                           f"{k.width} x {k.height} px: not a frame of this camera")
        try:
            seen[what] = measure(img, model, settings)
        except PerceptionError as e:
            raise CliError(f"{what} {path}: no far edge measured: {e}") from None
    m = seen["--image"]
    if "--reference" in seen:
        m = m.relative_to(seen["--reference"])
    return out | {"far_edge_x_m": m.far_edge_x_m, "dx_m": m.dx_m if "--reference" in seen else None,
                  "confidence": m.confidence, "corners_m": m.corners_m.tolist(), "residual_px": m.residual_px,
                  "reference_far_edge_x_m": seen["--reference"].far_edge_x_m if "--reference" in seen else None}


def _print_human(cmd: str, out: dict) -> None:
    if cmd == "calibrate-camera":
        print(f"camera written to {out['out']}: reprojection error {out['reprojection_error_px']:.3f} px (pose view "
              f"{out['pose_reprojection_error_px']:.3f} px), height {out['height_m']:.4f} m above the table, tilt "
              f"{out['tilt_deg']:.2f} deg from straight down")
        return
    if cmd == "measure":
        dx = "" if out["dx_m"] is None else f", dx {1e3 * out['dx_m']:+.2f} mm against {out['reference']}"
        print(f"far edge at x = {out['far_edge_x_m']:.5f} m{dx}, confidence {out['confidence']:.3f}")
        return
    if cmd == "fold":
        mode = "closed loop" if out["closed_loop"] else "open loop"
        print(f"{out['paper']} {out['crease']}, {mode}: fold length {1e3 * out['fold_length_m']:.1f} mm (target "
              f"{1e3 * out['target_fold_length_m']:.1f} mm), sliding {1e3 * out['sliding_m']:.1f} mm, "
              f"status {out['status']}")
        for st in out["steps"]:
            dxm = "-" if st["dx_measured_m"] is None else f"{1e3 * st['dx_measured_m']:.2f}"
            dxt = "-" if st["dx_true_m"] is None else f"{1e3 * st['dx_true_m']:.2f}"
            rp = "-" if st["replan_seconds"] is None else f"{1e3 * st['replan_seconds']:.1f} ms"
            print(f"  step {st['step']}: {st['status']}, dx measured {dxm} mm, true {dxt} mm, replan {rp}")
        if not out["completed"]:
            print(f"  not completed: {out['failure']}")
        if out.get("frames"):
            print(f"  {len(out['frames'])} frames written to {out['frames'][0].rsplit('/', 1)[0]}")
        if out.get("animation"):
            print(f"  animation written to {out['animation']}")
        return
    if cmd == "execute":
        print(f"{out['paper']}: {out['status']}, fold length {1e3 * out['fold_length_m']:.1f} mm (target "
              f"{1e3 * out['target_fold_length_m']:.1f} mm), sliding {1e3 * out['sliding_m']:.1f} mm, spin "
              f"{out['spin_error_deg']:.2f} deg, {out['snap_events']} snap event(s), {out['cpu_seconds']:.2f} CPU-s")
        if out["snap_events"]:
            print(f"  largest snap: energy released {1e3 * out['snap_energy_max_m']:.2f} mm of the sheet's weight, "
                  f"jump {1e3 * out['snap_jump_max_m']:.1f} mm")
        if out["no_fold_reason"]:
            print(f"  no fold: {out['no_fold_reason']}")
        if not out["completed"]:
            print(f"  stopped after {out['completed_waypoints']} of {out['waypoints']} waypoints: {out['failure']}")
        if out.get("animation"):
            print(f"  animation: {out['animation']} ({out['animation_frames']} frames)")
        return
    if cmd == "measure-lgb":
        line = f"L_gb = {out['lgb']:.5f} m   (lbar = l / L_gb = {out['lbar']:.4f}, eps = l_h / l = {out['eps']:.4f})"
        print(line)
        if "lgb_std" in out:
            n = len(out["drops"])
            print(f"  mean of {n} drops; spread (sample std) {out['lgb_std']:.5f} m "
                  f"({100 * out['lgb_std'] / out['lgb']:.2f} %)")
        print(f"  a +/-{1e3 * out['drop_uncertainty']:g} mm drop reading moves L_gb by "
              f"{100 * out['relative_uncertainty']:.2f} %")
        return
    if cmd in ("plan", "baseline"):
        sc = out["scenario"]
        print(f"{sc['paper']} C = {sc['C_m']} m (L_gb = {sc['lgb_m']} m), {out.get('method', 'nfm')}: "
              f"{out['points']} points, start {_pt(out['start'])} m, goal {_pt(out['goal'])} m")
        if out.get("cost") is not None:
            meth = out.get("method", "nfm")
            what = "lambda over the grid path" if meth == "nfm" else f"the {meth} model's own lambda along its path"
            print(f"  cost (sum of {what}) {out['cost']:.4f}, max lambda {out['max_lambda']:.4f}, "
                  f"share above mu_s = {out['mu_s']}: {100 * out['share_above_mu_s']:.1f} %")
        if out.get("objective") == "sheet":
            print(f"  peak whole-sheet demand D = {out['peak_demand']:.4f} at point {out['peak_index']} (limit "
                  f"mu_s - margin = {out['demand_limit']:.4f}); departure: {out['lift']['departure']['kind']}; goal "
                  f"height {1e3 * out['goal_choice']['z_m']:.1f} mm; max kappa_bar {out['max_kappa_bar']:.3f}, "
                  f"lowest jaw tip {1e3 * out['min_jaw_tip_m']:.2f} mm")
        print(f"  computed in {1e3 * out['plan_seconds']:.1f} ms" + (f"; written to {out['out']}" if out.get("out")
                                                                      else " (no --out: nothing written)"))
        return
    if cmd == "verify":
        _print_verify(out)
    if cmd in ("lineage", "versions"):
        from paperfold.store import format_lineage, format_versions

        print(format_lineage(out) if cmd == "lineage" else format_versions(out))
        return
    if cmd == "query" and "lambda" in out:
        flag = "" if out["in_workspace"] else "   OUTSIDE the training workspace: do not trust"
        print(f"lambda = {out['lambda']:.5f}   alpha = {out['alpha']:.5f} rad   ls_bar = {out['ls_bar']:.5f}   "
              f"fx_bar = {out['fx_bar']:.5f}   fn_bar = {out['fn_bar']:.5f}{flag}")
        print("  raw outputs: " + ", ".join(f"{k} = {v:.6f}" for k, v in out["raw"].items()))
        return
    for k, v in out.items():
        print(f"{k}: {v}")


def _scenario_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--paper", help="a paper of the config (A4, US, CB, OR, ...)")
    p.add_argument("--crease", default="half", type=crease,
                   help="'half' (C = the paper's length) or C in metres (default half)")
    p.add_argument("--lgb", type=positive_length("L_gb"), help="L_gb [m] of a paper not in the config (with --length)")
    p.add_argument("--length", type=positive_length("length"),
                   help="length [m] of a paper not in the config (with --lgb)")
    p.add_argument("--penalty-ls-bar", type=non_negative_float, default=None,
                   help="l_s penalty threshold of the paper (default: its config entry's penalty_ls_bar, "
                        f"else {PENALTY_LS_BAR}; 0: no penalty region)")
    p.add_argument("--config", default=None, type=CONFIG_FILE,
                   help="config file for papers/planning/robot (default ./config.yaml)")
    p.add_argument("--out", default=None, type=output_path(),
                   help="trajectory CSV to write (a sidecar .json goes beside it)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (points, cost, max_lambda, plan_seconds, start, goal, out, ...)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="paperfold",
        description="Neural force manifolds for single-arm robotic paper folding: "
        "DER simulation, calibration and planning.",
    )
    p.add_argument("--version", action="version", version=f"paperfold {paperfold.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    h = sub.add_parser("hang", help="solve the hanging strip (clamped horizontally, own weight) for one lbar")
    h.add_argument("--lbar", type=positive_float, required=True, help="strip length over L_gb [-]")
    h.add_argument("--n-edges", type=int_at_least(2), default=200, help="DER edges (default 200)")
    h.add_argument("--max-iter", type=positive_int, default=500,
                   help="limit on the Newton iterations of all load steps together (default 500)")
    h.add_argument("--json", action="store_true", help="print one JSON object")
    h.set_defaults(func=_cmd_hang)

    m = sub.add_parser(
        "measure-lgb",
        help="L_gb of a paper from a hanging test",
        description="Clamp the sheet horizontally along one edge, let the rest hang, measure the vertical "
        "drop l_h of the free edge below the clamp and the hanging length l. Gives L_gb = l / lbar(l_h / l).",
    )
    m.add_argument("--length", type=positive_float, required=True, help="hanging length l [m]")
    m.add_argument("--drop", type=positive_float, action="append", required=True,
                   help="measured drop l_h [m]; repeat for several measurements")
    m.add_argument("--drop-uncertainty", type=positive_float, default=1e-3,
                   help="how well a drop is read [m] (default 0.001)")
    m.add_argument("--json", action="store_true", help="print one JSON object (keys lgb, lbar, eps, ...)")
    m.set_defaults(func=_cmd_measure_lgb)
    sp = sub.add_parser(
        "simulate-point",
        help="DER equilibrium of the suspended region for one grip position (nondimensional)",
        description="Solves the suspended region (docs/design.md section 2) for the grip at (x_bar, z_bar) "
        "[units of L_gb], reached by continuation on the primary branch; prints lambda, alpha, ls_bar and "
        "the forces in units of rho g A L_gb. A position with no valid equilibrium exits non-zero.",
    )
    sp.add_argument("--x-bar", type=finite_float, required=True)
    sp.add_argument("--z-bar", type=finite_float, required=True)
    sp.add_argument("--config", default=None, type=CONFIG_FILE,
                    help="config.yaml whose sampling/simulation sections set the resolution (default: built-in)")
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.set_defaults(func=_cmd_simulate_point)

    vf = sub.add_parser(
        "verify",
        help="re-solve the DER along a trajectory and report the network's errors there",
        description="Solves the suspended region with the DER (simulate-point, warm-started along the path) at "
        "points spread evenly along a trajectory CSV (any method's) and reports the network's errors there "
        "(lambda, alpha, ls_bar: median and worst, over the points inside W), the error of the trajectory's "
        "own alpha column, the physics' own lambda profile and the points with no valid equilibrium.",
    )
    vf.add_argument("--trajectory", required=True, type=TRAJECTORY_FILE,
                    help="trajectory CSV (its sidecar .json beside it)")
    vf.add_argument("--model", default=DEFAULT_MODEL, type=MODEL_FILE,
                    help="trained network (default %(default)s)")
    vf.add_argument("--points", type=int_at_least(2), default=16, help="DER solves along the path (default 16)")
    vf.add_argument("--config", default=None, type=CONFIG_FILE,
                    help="config.yaml whose sampling/simulation sections set the DER resolution (default: built-in)")
    vf.add_argument("--out", default=None, type=output_path(), help="write the full report (JSON) here")
    vf.add_argument("--json", action="store_true", help="print one JSON object (the full report)")
    vf.set_defaults(func=_cmd_verify)

    q = sub.add_parser(
        "query",
        help="the neural force manifold at a grip position (or a CSV of them)",
        description="Evaluates a trained network (results/model/nfm.pt) at (x_bar, z_bar) [units of L_gb]: "
        "lambda = F_t/F_n, the no-moment grip angle alpha [rad] and the suspended length ls_bar, plus the raw "
        "outputs. A point outside the training data's workspace is answered but flagged in_workspace: false.",
    )
    q.add_argument("--model", required=True, type=MODEL_FILE, help="checkpoint written by the training rule")
    q.add_argument("--x-bar", type=finite_float)
    q.add_argument("--z-bar", type=finite_float)
    q.add_argument("--input", help="CSV with columns x_bar,z_bar (other columns are kept)")
    q.add_argument("--output", type=output_path(),
                   help="CSV to write: the input plus lambda,alpha,ls_bar,psi,in_workspace")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.set_defaults(func=_cmd_query)

    pl = sub.add_parser(
        "plan",
        help="plan a folding trajectory over the neural force manifold",
        description="Least-lambda gripper path (uniform cost search over the discretised manifold, smoothed) "
        "for a paper and crease, in L_gb units, metres and the robot base frame. The CSV's columns are "
        "documented in paperfold.trajectory; a sidecar JSON holds provenance and figures.",
    )
    _scenario_options(pl)
    pl.add_argument("--model", default=DEFAULT_MODEL, type=MODEL_FILE,
                    help="trained network (default %(default)s)")
    pl.add_argument("--grid", default=None, type=output_path(),
                    help="tabulated network (default: manifold_grid.npz beside the model; made if missing or stale)")
    pl.add_argument("--objective", default="paper", choices=("paper", "sheet"),
                    help="paper: the paper's sum of lambda (default); sheet: the whole sheet's friction demand from "
                         "the flat grasp, its peak minimised first (docs/planning.md)")
    pl.add_argument("--sheet-manifold", default=None, type=SHEET_MANIFOLD_FILE,
                    help=f"the sheet objective's tabulated dataset (default {DEFAULT_SHEET_MANIFOLD})")
    pl.add_argument("--liftoff", default=None, type=LIFTOFF_FILE,
                    help="the sheet objective's solved flips and stand-ups of this paper (default results/planning/"
                         "{paper}_liftoff.npz where it exists; without one the plan departs from the lift curve only)")
    pl.set_defaults(func=_cmd_plan)

    bl = sub.add_parser(
        "baseline",
        help="a baseline folding trajectory (intuitive half circle, or the SOTA static planner)",
        description="The paper's baselines in the planner's trajectory format (columns of "
        "paperfold.trajectory, sidecar JSON with the same keys as `plan`). intuitive: the half circle of "
        "radius C/2 (M = 250), no mechanics (lambda NaN). sota: Petrik et al.'s static heavy-elastica planner; "
        "its lambda column is the SOTA model's own friction demand |F_x|/F_n. A method that cannot fold the "
        "scenario exits with status 2 and the reason, writing nothing.",
    )
    bl.add_argument("--method", required=True, choices=BASELINE_METHODS, help="which baseline")
    _scenario_options(bl)
    bl.set_defaults(func=_cmd_baseline)

    ex = sub.add_parser(
        "execute",
        help="execute a trajectory on the simulated sheet (a whole paper on a table with Coulomb friction)",
        description="Runs any trajectory file of the project's format (planner or baseline) on the simulated "
        "robot: the flat sheet gripped at (0, 0), a straight approach to the first waypoint, then the waypoints. "
        "Prints the fold length after an ideal crease, the sliding of the far edge, the spin error and snap "
        "events, and the status (completed, incomplete, no_fold; infeasible: a waypoint puts the gripper's jaw, "
        "robot.jaw.depth_m of the config, below the table, refused with exit status 2). Unperturbed unless --seed "
        "draws a trial's perturbation. Writes nothing but the --animation GIF.",
    )
    ex.add_argument("--trajectory", required=True, type=TRAJECTORY_FILE, help="trajectory CSV (with its sidecar JSON)")
    ex.add_argument("--paper", required=True, help="a paper of the config (A4, US, CB, OR, ...)")
    ex.add_argument("--mu-s", type=non_negative_float, default=MU_S,
                    help=f"static friction coefficient (default {MU_S})")
    ex.add_argument("--mu-k", type=non_negative_float, default=MU_K,
                    help=f"kinetic friction coefficient (default {MU_K})")
    ex.add_argument("--seed", type=non_negative_int, default=None, help="draw a trial's perturbation with this seed")
    ex.add_argument("--mu-right", type=non_negative_float, default=None,
                    help="--engine mujoco: the table's friction under the sheet's right half (y > w/2; default "
                    "--mu-s): a friction difference between the halves spins the sheet")
    ex.add_argument("--engine", choices=("planar", "mujoco"), default="planar",
                    help="planar: the planar rod (default); mujoco: the 3D shell sheet of docs/referee3d.md (the "
                    "ribbon referee of a rectangle, or with --width the full-width sheet; one friction coefficient, "
                    "--mu-s and --mu-right, or --seed's draw)")
    ex.add_argument("--width", type=positive_float, default=None, metavar="W",
                    help="the sheet's width [m] (default the paper's): the spin error's w; with --engine mujoco the "
                    "full-width sheet of the width study (a narrow strip: 0.025)")
    ex.add_argument("--config", default=None, type=CONFIG_FILE,
                    help="config file for the papers (default ./config.yaml)")
    ex.add_argument("--animation", default=None, type=output_path(), metavar="FILE.gif",
                    help="also write a GIF of the side view (its directory must exist)")
    ex.add_argument("--json", action="store_true",
                    help="print one JSON object (fold_length_m, sliding_m, snap_events, cpu_seconds, ...)")
    ex.set_defaults(func=_cmd_execute)

    fo = sub.add_parser(
        "fold",
        help="fold on the simulated robot with the simulated camera: the paper's open or closed loop (MPC)",
        description="Executes a planned trajectory on the simulated sheet in N parts (config online.mpc); after "
        "each part the rendered top-down camera image is measured (perception) and, in closed loop, the next part "
        "is replanned from the shifted start (paper Algorithm 2). Prints the fold length, the sliding measured "
        "and true per step and the replan times. Writes nothing unless --frames or --animation.",
    )
    fo.add_argument("--paper", required=True, help="a paper of the config (A4, US, CB, OR, ...)")
    fo.add_argument("--crease", default="half", type=crease, help="'half' or C in metres, as in the trajectory's name")
    mode = fo.add_mutually_exclusive_group()
    mode.add_argument("--closed-loop", action="store_true", default=True, help="replan after each part (default)")
    mode.add_argument("--open-loop", action="store_true", help="the same parts and frames, no replanning")
    fo.add_argument("--trajectory", default=None, type=TRAJECTORY_FILE,
                    help="default results/trajectories/{paper}_{crease}.csv")
    fo.add_argument("--model", default=DEFAULT_MODEL, type=MODEL_FILE,
                    help="trained network (default %(default)s)")
    fo.add_argument("--mu-s", type=non_negative_float, default=MU_S, help=f"static friction (default {MU_S})")
    fo.add_argument("--mu-k", type=non_negative_float, default=None, help="kinetic friction (default: --mu-s)")
    fo.add_argument("--seed", type=non_negative_int, default=None,
                    help="draw a trial's perturbation: friction per half, true L_gb, gripper jitter")
    fo.add_argument("--config", default=None, type=CONFIG_FILE, help="config file (default ./config.yaml)")
    fo.add_argument("--frames", default=None, type=output_path(directory=True), metavar="DIR",
                    help="write each camera frame as DIR/frame_NN.png with the detected far edge, the desired "
                    "end-effector line (solid green, x = C + measured dx) and the crease line (dashed blue, x = C/2) "
                    "(the folder's parent must exist)")
    fo.add_argument("--animation", default=None, type=output_path(), metavar="GIF",
                    help="write the annotated frames as an animated GIF (its folder must exist)")
    fo.add_argument("--json", action="store_true", help="print one JSON object (fold_length_m, sliding_m, steps)")
    fo.set_defaults(func=_cmd_fold)
    cc = sub.add_parser(
        "calibrate-camera",
        help="the camera's intrinsics and pose above the table from images of a printed ChArUco board",
        description="Finds a ChArUco board (cv2.aruco.CharucoDetector) in every image, estimates the intrinsics and "
        "distortion from all of them (cv2.calibrateCamera) unless --intrinsics gives them, and the camera's pose from "
        "the LAST image (cv2.solvePnP), which shows the board lying flat, face up, on the table: the origin of its "
        "OpenCV board frame (the outer corner of its first square, top-left in generateImage) at --board-origin-m "
        "in the paper frame, its x along the table's +x. Writes camera.yaml (online.camera.calibration) and prints "
        "the reprojection error, the height above the table and the tilt from straight down. Refuses (exit "
        "status 2, nothing written) a board not found, too few corners or a reprojection error above the limit.",
    )
    cc.add_argument("--images", nargs="+", required=True, type=input_file("image"), metavar="IMG",
                    help="views of the board; the last one lies flat on the table and gives the pose")
    cc.add_argument("--board", default="7x5", help="squares X x Y, as cv2.aruco.CharucoBoard counts them (default 7x5)")
    cc.add_argument("--square-m", type=positive_length("the square"), default=0.030, help="square side [m] (0.030)")
    cc.add_argument("--marker-m", type=positive_length("the marker"), default=0.022, help="marker side [m] (0.022)")
    cc.add_argument("--dictionary", default="DICT_5X5_100", help="ArUco dictionary (default DICT_5X5_100)")
    cc.add_argument("--board-origin-m", type=finite_float, nargs=2, required=True, metavar=("X", "Y"),
                    help="where the board frame's origin lies on the table, in the paper frame [m]")
    cc.add_argument("--intrinsics", default=None, type=input_file("camera file"), metavar="CAMERA.yaml",
                    help="take the intrinsics from this camera file and solve only the pose (any number of images)")
    cc.add_argument("--max-error-px", type=positive_float, default=1.0,
                    help="refuse a calibration whose RMS reprojection error exceeds this [px] (default 1.0)")
    cc.add_argument("--out", required=True, type=output_path(), metavar="CAMERA.yaml", help="camera file to write")
    cc.add_argument("--json", action="store_true",
                    help="print one JSON object (reprojection_error_px, height_m, tilt_deg, centre_m, out, ...)")
    cc.set_defaults(func=_cmd_calibrate_camera)

    me = sub.add_parser(
        "measure",
        help="the paper's far edge on the table from one camera frame (perception through a calibrated camera)",
        description="Segments the paper in the frame, maps its far edge to the table through the camera file's "
        "model (any pose) and fits lines there; prints the far edge's x [m], dx against --reference and the "
        "confidence. A frame with no measurable far edge, of another resolution than the camera's, or a camera "
        "file without a pose: exit status 2 with the reason. Writes nothing.",
    )
    me.add_argument("--image", required=True, type=input_file("image"), metavar="FRAME.png", help="the frame")
    me.add_argument("--camera", required=True, type=input_file("camera file"), metavar="CAMERA.yaml",
                    help="written by paperfold calibrate-camera")
    me.add_argument("--reference", default=None, type=input_file("image"), metavar="FIRST.png",
                    help="the frame dx is measured from (before any sliding)")
    me.add_argument("--far-end", default="edge", choices=("edge", "tip"),
                    help="edge: a rectangular sheet's two far corners; tip: a square folded along its diagonal")
    me.add_argument("--config", default=None, type=CONFIG_FILE, help="config file for online.perception")
    me.add_argument("--json", action="store_true",
                    help="print one JSON object (far_edge_x_m, dx_m, confidence, corners_m, ...)")
    me.set_defaults(func=_cmd_measure)
    li = sub.add_parser(
        "lineage",
        help="trace a trajectory to its manifold tabulation, network, dataset and shards; check every hash",
        description="Prints the chain trajectory -> manifold tabulation -> network -> dataset -> shards, each with "
        "its version, content hash, config digest, code version and creation time, and checks each file on disk "
        "against the hash its child recorded. Exit status 1 when a link is missing or changed.",
    )
    li.add_argument("trajectory", type=_lineage_target, help="a trajectory CSV, e.g. results/trajectories/A4_half.csv")
    li.add_argument("--root", default=None, type=input_dir("folder"),
                    help="folder the recorded relative paths start from (default: the "
                    "one holding the trajectory's results/)")
    li.add_argument("--json", action="store_true", help="print one JSON object")
    li.set_defaults(func=_cmd_lineage)

    ve = sub.add_parser(
        "versions",
        help="the versions in the output store, with the config values in which they differ",
        description="Lists the versioned artifacts in the store ($SNAKEMAKE_OUTPUT_CACHE, default ./store) by "
        "kind, marks those results/ links to now, and shows the config values in which versions of a kind differ.",
    )
    ve.add_argument("--store", default=None, type=input_dir("store folder"),
                    help="the store folder (default $SNAKEMAKE_OUTPUT_CACHE or ./store)")
    ve.add_argument("--results", default="results", type=_results_folder,
                    help="the results folder whose links mark versions in use")
    ve.add_argument("--json", action="store_true", help="print one JSON object")
    ve.set_defaults(func=_cmd_versions)
    return p


def _cmd_lineage(args: argparse.Namespace) -> dict:
    from paperfold.store import lineage

    return lineage(args.trajectory, args.root)


def _cmd_versions(args: argparse.Namespace) -> dict:
    from paperfold.store import StoreError, list_versions

    try:
        return list_versions(args.store, args.results)
    except StoreError as e:
        raise CliError(str(e)) from None


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit status (2: a bad argument or an error the user can act on)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse's message is printed; --help and --version end here too, with 0
        return int(e.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    from paperfold.provenance import ArtifactError

    try:
        out = args.func(args)
    except (CliError, ArtifactError) as e:  # ArtifactError: a stored file changed since it was written
        if getattr(args, "json", False) and getattr(e, "payload", None):
            print(json.dumps(e.payload))
        print(f"paperfold {args.command}: error: {e}", file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(json.dumps(out))
    else:
        _print_human(args.command, out)
    return 1 if args.command == "lineage" and not out["ok"] else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
