"""The commands over the neural force manifold and the plans made on it: ``verify`` (the DER along a trajectory
against the network), ``query`` (the network at a point or a CSV of points), ``plan`` (a trajectory over the
manifold) and ``baseline`` (the paper's baselines in the same format). They share the trained network
(``--model``) and the scenario of a paper and crease (:func:`paperfold.cli.options.scenario_options`)."""

from __future__ import annotations

import argparse
import os
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd

from paperfold.baselines.run import METHODS, run_baseline
from paperfold.baselines.sota import BaselineError
from paperfold.cli.options import (
    COMMAND_HELP,
    MODEL_FILE,
    TRAJECTORY_FILE,
    CliError,
    add_config,
    add_json,
    add_model,
    check_outputs,
    config_sections,
    GRIP_BAR,
    MAX_POINTS,
    input_file,
    int_at_least,
    number_in,
    output_path,
    print_fields,
    scenario_options,
)
from paperfold.experiments.verification import verify_trajectory
from paperfold.manifold.dataset import load_sample_config
from paperfold.nfm.model import NFM, OUTPUTS, CheckpointError
from paperfold.planning.liftoff import LiftoffLibrary
from paperfold.planning.scenarios import (
    PlanningSettings,
    ScenarioError,
    build_manifold_grid,
    plan_scenario,
    scenario,
)
from paperfold.planning.sheet import SheetManifold, plan_sheet_scenario
from paperfold.planning.tabulation import GridManifold
from paperfold.provenance import atomic_path, atomic_write_text, dumps, file_sha256, verify_artifact, write_sidecar
from paperfold.trajectory import RobotFrame, sidecar_of

DEFAULT_SHEET_MANIFOLD = Path("results/dataset/sheet_manifold.npz")
SHEET_MANIFOLD_FILE = input_file("sheet manifold", "make one: snakemake -j2 results/dataset/sheet_manifold.npz")
LIFTOFF_FILE = input_file("lift-off library", "make one: snakemake -j2 results/planning/A4_liftoff.npz")


def _load_model(path):
    try:
        return NFM.load(path)
    except CheckpointError as e:
        raise CliError(str(e)) from None


def _cmd_verify(args: argparse.Namespace) -> dict:
    check_outputs({"--out": args.out}, {"--trajectory": [args.trajectory, sidecar_of(args.trajectory)],
                                        "--model": args.model, "--config": args.config})
    model = _load_model(args.model)
    try:
        cfg = load_sample_config(args.config)
    except ValueError as e:  # the config's own message, which names the config
        raise CliError(str(e)) from None
    jaw = config_sections(args.config)["robot"]["jaw"]
    try:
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
              f"row {j['min_tip_index']}; {j['violations']} rows below the table (what execute refuses), "
              f"{j.get('within_clearance', 0)} within the {1e3 * j['clearance_m']:g} mm clearance or below")
    for r in out["no_equilibrium"]:
        print(f"  row {r['index']}: no DER equilibrium: {r['reason']}")


def _print_verify_report(out: dict) -> None:
    """The report's summary, then each of its fields on a line."""
    _print_verify(out)
    print_fields(out)


def _pt(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f})"


def _cmd_query(args: argparse.Namespace) -> dict:
    check_outputs({"--output": args.output}, {"--model": args.model, "--input": args.input})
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
    return {
        "x_bar": args.x_bar, "z_bar": args.z_bar,
        "lambda": float(p["lambda"][0]), "alpha": float(p["alpha"][0]), "ls_bar": float(p["ls_bar"][0]),
        "fx_bar": float(p["fx_bar"][0]), "fn_bar": float(p["fn_bar"][0]),
        "in_workspace": bool(p["in_workspace"][0]),
        "raw": {k: float(v) for k, v in zip(OUTPUTS, raw)},
        "model": str(args.model), "dataset_version": model.meta.get("dataset_version"),
    }


def _query_file(model, inp, outp) -> dict:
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


def _print_query(out: dict) -> None:
    if "lambda" not in out:  # --input: the file's counts
        print_fields(out)
        return
    flag = "" if out["in_workspace"] else "   OUTSIDE the training workspace: do not trust"
    print(f"lambda = {out['lambda']:.5f}   alpha = {out['alpha']:.5f} rad   ls_bar = {out['ls_bar']:.5f}   "
          f"fx_bar = {out['fx_bar']:.5f}   fn_bar = {out['fn_bar']:.5f}{flag}")
    print("  raw outputs: " + ", ".join(f"{k} = {v:.6f}" for k, v in out["raw"].items()))


def _scenario_args(args):
    cfg = config_sections(args.config)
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


def default_cache_dir() -> Path:
    """``plan``'s cache folder: ``$XDG_CACHE_HOME/paperfold``, else ``~/.cache/paperfold``."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "paperfold"


def _cache_dir(text: str) -> Path:
    """``--cache-dir``: a folder, or a path where none exists yet (made when the first table is kept)."""
    if not text or (Path(text).exists() and not Path(text).is_dir()):
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder")
    parent = os.path.dirname(os.path.normpath(text)) or "."
    if not Path(text).is_dir() and not os.path.isdir(parent):
        raise argparse.ArgumentTypeError(f"{text!r}: its folder {parent}/ does not exist (only the cache folder "
                                         "itself is made)")
    return Path(text)


_cache_dir.__name__ = "output_dir"  # a folder to write, for the messages and the command line's property test


def _grid_cache_file(cache_dir: Path, model_sha: str, spacing: float) -> Path:
    return Path(cache_dir) / f"manifold_grid-{model_sha[:16]}-{spacing:.6g}.npz"


def _matching_grid(path: Path, sha: str, spacing: float):
    """The table at ``path`` when it was made from the model of hash ``sha`` at ``spacing`` (checked against its
    sidecar's hash, :func:`~paperfold.provenance.verify_artifact`), else None."""
    if not path.is_file():
        return None
    verify_artifact(path)
    try:
        g = GridManifold.load(path)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as e:
        raise CliError(f"{path}: not a tabulated network ({str(e)[:120]})") from None
    ok = g.metadata.get("model_sha256") == sha and abs(float(g.metadata.get("spacing", -1)) - spacing) < 1e-12
    return g if ok else None


def _plan_inputs(args: argparse.Namespace) -> dict:
    return {"--model": args.model, "--grid": args.grid, "--config": args.config or (
        "config.yaml" if Path("config.yaml").is_file() else None), "--sheet-manifold": args.sheet_manifold,
        "--liftoff": args.liftoff}


def _cmd_plan(args: argparse.Namespace) -> dict:
    check_outputs({"--out": args.out}, _plan_inputs(args), pairs=("--out",))
    sc, settings, cfg = _scenario_args(args)
    if args.objective == "sheet":
        return _cmd_plan_sheet(args, sc, settings, cfg)
    model = _load_model(args.model)
    sha, spacing = file_sha256(args.model), settings.grid_spacing_bar
    cache_file = _grid_cache_file(args.cache_dir or default_cache_dir(), sha, spacing)
    if args.grid is not None:  # read, never written
        grid = _matching_grid(Path(args.grid), sha, spacing)
        if grid is None:
            raise CliError(f"--grid {args.grid}: not a tabulation of {args.model} at the grid spacing {spacing:g} "
                           "(planning.grid_spacing_bar); leave --grid out and plan makes one")
        made = False
    else:  # the pipeline's table beside the model, then the cache folder's, else made now
        grid = _matching_grid(Path(args.model).with_name("manifold_grid.npz"), sha, spacing) \
            or _matching_grid(cache_file, sha, spacing)
        made = grid is None
        if made:
            grid = build_manifold_grid(model, spacing, sha)
    try:
        _, summary = plan_scenario(sc, model, sha, grid, settings, out=args.out,
                                   frame=RobotFrame.from_dict(cfg["robot"]), config=cfg)
    except ScenarioError as e:
        raise CliError(str(e)) from None
    if made:  # only after the plan succeeded, into the cache folder only, atomically; a place not writable is no error
        try:
            cache_file.parent.mkdir(parents=True, exist_ok=True)
            grid.save(cache_file)
            write_sidecar(cache_file, {"model_sha256": sha, "spacing": spacing})
        except OSError:
            pass
    summary.setdefault("out", None)
    return _plan_json(summary)


def _cmd_baseline(args: argparse.Namespace) -> dict:
    check_outputs({"--out": args.out}, {"--config": args.config}, pairs=("--out",))
    sc, settings, cfg = _scenario_args(args)
    try:
        summary = run_baseline(sc, args.method, mu_s=settings.mu_s, out=args.out,
                               frame=RobotFrame.from_dict(cfg["robot"]), config=cfg)
    except BaselineError as e:
        raise CliError(f"the {args.method} baseline cannot fold {sc.name} (C = {sc.c} m, L_gb = {sc.lgb} m): "
                       f"{e}") from None
    return _plan_json(summary)


def _cmd_plan_sheet(args: argparse.Namespace, sc, settings, cfg) -> dict:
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


def _print_plan(out: dict) -> None:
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


def _baseline_method() -> argparse.ArgumentParser:
    """``baseline``'s ``--method``, a parent parser of its own so that it precedes the scenario options."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--method", required=True, choices=METHODS, help="which baseline")
    return p


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The family's commands on the top-level parser's subcommands ``sub``."""
    vf = sub.add_parser(
        "verify",
        help=COMMAND_HELP["verify"],
        description="Solves the suspended region with the DER (simulate-point, warm-started along the path) at "
        "points spread evenly along a trajectory CSV (any method's) and reports the network's errors there "
        "(lambda, alpha, ls_bar: median and worst, over the points inside W), the error of the trajectory's "
        "own alpha column, the physics' own lambda profile and the points with no valid equilibrium.",
    )
    vf.add_argument("--trajectory", required=True, type=TRAJECTORY_FILE,
                    help="trajectory CSV (its sidecar .json beside it)")
    add_model(vf)
    vf.add_argument("--points", type=int_at_least(2, MAX_POINTS), default=16,
                    help=f"DER solves along the path (default 16, at most {MAX_POINTS})")
    add_config(vf, "config.yaml whose sampling/simulation sections set the DER resolution (default: built-in)")
    vf.add_argument("--out", default=None, type=output_path(), help="write the full report (JSON) here")
    add_json(vf, "the full report")
    vf.set_defaults(func=_cmd_verify, printer=_print_verify_report)

    q = sub.add_parser(
        "query",
        help=COMMAND_HELP["query"],
        description="Evaluates a trained network (results/model/nfm.pt) at (x_bar, z_bar) [units of L_gb]: "
        "lambda = F_t/F_n, the no-moment grip angle alpha [rad] and the suspended length ls_bar, plus the raw "
        "outputs. A point outside the training data's workspace is answered but flagged in_workspace: false.",
    )
    q.add_argument("--model", required=True, type=MODEL_FILE, help="checkpoint written by the training rule")
    q.add_argument("--x-bar", type=number_in(-GRIP_BAR, GRIP_BAR), help="[L_gb]")
    q.add_argument("--z-bar", type=number_in(-GRIP_BAR, GRIP_BAR), help="[L_gb]")
    q.add_argument("--input", help="CSV with columns x_bar,z_bar (other columns are kept)")
    q.add_argument("--output", type=output_path(),
                   help="CSV to write: the input plus lambda,alpha,ls_bar,psi,in_workspace")
    add_json(q)
    q.set_defaults(func=_cmd_query, printer=_print_query)

    pl = sub.add_parser(
        "plan",
        parents=[scenario_options()],
        help=COMMAND_HELP["plan"],
        description="Least-lambda gripper path (uniform cost search over the discretised manifold, smoothed) "
        "for a paper and crease, in L_gb units, metres and the robot base frame. The CSV's columns are "
        "documented in paperfold.trajectory; a sidecar JSON holds provenance and figures.",
    )
    add_model(pl)
    pl.add_argument("--grid", default=None, type=input_file("tabulated network"),
                    help="a tabulated network of --model to read (never written; default: manifold_grid.npz beside "
                         "the model where it is this model's at the config's spacing, else the cache folder's, else "
                         "made and, once the plan succeeded, kept in the cache folder)")
    pl.add_argument("--cache-dir", default=None, type=_cache_dir, metavar="DIR",
                    help="the cache folder of the tables plan makes (default $XDG_CACHE_HOME/paperfold, else "
                         "~/.cache/paperfold)")
    pl.add_argument("--objective", default="paper", choices=("paper", "sheet"),
                    help="paper: the paper's sum of lambda (default); sheet: the whole sheet's friction demand from "
                         "the flat grasp, its peak minimised first (docs/planning.md)")
    pl.add_argument("--sheet-manifold", default=None, type=SHEET_MANIFOLD_FILE,
                    help=f"the sheet objective's tabulated dataset (default {DEFAULT_SHEET_MANIFOLD})")
    pl.add_argument("--liftoff", default=None, type=LIFTOFF_FILE,
                    help="the sheet objective's solved flips and stand-ups of this paper (default results/planning/"
                         "{paper}_liftoff.npz where it exists; without one the plan departs from the lift curve only)")
    pl.set_defaults(func=_cmd_plan, printer=_print_plan)

    bl = sub.add_parser(
        "baseline",
        parents=[_baseline_method(), scenario_options()],
        help=COMMAND_HELP["baseline"],
        description="The paper's baselines in the planner's trajectory format (columns of "
        "paperfold.trajectory, sidecar JSON with the same keys as `plan`). intuitive: the half circle of "
        "radius C/2 (M = 250), no mechanics (lambda NaN). sota: Petrik et al.'s static heavy-elastica planner; "
        "its lambda column is the SOTA model's own friction demand |F_x|/F_n. A method that cannot fold the "
        "scenario exits with status 2 and the reason, writing nothing.",
    )
    bl.set_defaults(func=_cmd_baseline, printer=_print_plan)
