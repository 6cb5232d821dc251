"""The commands that run a trajectory on the simulated sheet: ``execute`` (once, on the planar or the 3D engine)
and ``fold`` (in parts, with the simulated camera, open or closed loop). They share the paper of the config, the
table's friction (``--mu-s``, ``--mu-k``), ``--seed``'s draw of a trial's perturbation and the ``--animation``
GIF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from paperfold.cli.options import (
    COMMAND_HELP,
    PAPER_HELP,
    TRAJECTORY_FILE,
    CliError,
    add_config,
    add_json,
    add_model,
    check_outputs,
    config_sections,
    crease,
    friction,
    output_path,
    positive_length,
    seed,
)
from paperfold.defaults import MU_K, MU_S
from paperfold.experiments.execution import execute_seeded, seeded_perturbation
from paperfold.experiments.width3d import width_settings
from paperfold.figures.experiments import write_animation
from paperfold.gripper import TABLE_TOLERANCE_M, jaw_tip_heights, table_violations
from paperfold.referee.core import InfeasibleTrajectory, TrajectoryError
from paperfold.referee.mujoco.engine import STRIP_WIDTH_M, MujocoSettings
from paperfold.referee.planar.execute import load_trajectory
from paperfold.rod.sheet import sheet_profile
from paperfold.rod.sheet_simulator import ExecutionError
from paperfold.trajectory import sidecar_of


def _table_rule(poses, jaw_depth: float, where: dict) -> None:
    """Refuse (exit 2, status infeasible) a trajectory whose jaw tip is below the table by the table rule every
    command applies (:func:`paperfold.gripper.table_violations`, as ``verify``'s ``violations``)."""
    bad = table_violations(poses[:, 1], poses[:, 2], jaw_depth)
    if bad.size:
        k = int(bad[0])
        tip = float(jaw_tip_heights(poses[k], jaw_depth)[0])
        pose = [float(v) for v in poses[k]]
        msg = (f"{where['trajectory']}: waypoint {k} (x {pose[0]:.4g} m, z {pose[1]:.4g} m, alpha {pose[2]:.4g} rad) "
               f"puts the jaw's tip (depth {jaw_depth:.4g} m) {-tip:.3g} m below the table (more than "
               f"{TABLE_TOLERANCE_M:g} m): {bad.size} waypoint(s) break the table rule; nothing was run")
        raise CliError(msg, {"status": "infeasible", "failure": msg, "waypoint": k, "pose": pose,
                             "jaw_tip_below_table_m": -tip, "jaw_depth_m": jaw_depth} | where)


def _frames_folder(text: str) -> str:
    """``fold --frames``: a folder to write (its parent exists) that holds no frames of an earlier run (a frame
    of that run with a number this run does not reach would be taken for one of this run's)."""
    output_path(directory=True)(text)
    old = sorted(Path(text).glob("frame_*.png")) if Path(text).is_dir() else []
    if old:
        raise argparse.ArgumentTypeError(f"{text}: holds {len(old)} frames of an earlier run ({old[0].name}, ...); "
                                         "remove them or give another folder")
    return text


_frames_folder.__name__ = "output_dir"


def _cmd_execute(args: argparse.Namespace) -> dict:
    check_outputs({"--animation": args.animation}, {"--trajectory": [args.trajectory, sidecar_of(args.trajectory)],
                                                    "--config": args.config})
    cfg = config_sections(args.config)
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
    mujoco = args.engine == "mujoco"
    # the command line's own refusals, in its options' names (the library refuses the same in its arguments')
    if mujoco and profile != "uniform":
        raise CliError(f"paper {args.paper!r}: the 3D engine meshes rectangles only (its strip referee)")
    if mujoco and args.seed is not None and args.mu_right is not None:
        raise CliError("--seed draws each half's friction around --mu-s (MuJoCo's one coefficient; --mu-k is not "
                       "used): give no --mu-right")
    if not mujoco and args.mu_right is not None:
        raise CliError("--mu-right: per-half table friction is the 3D engine's (--engine mujoco); the planar "
                       "engine's halves get their frictions from --seed's draw")
    if mujoco and args.width is not None:
        try:
            width_settings(float(args.width), MujocoSettings())
        except ValueError as e:
            raise CliError(f"--width {args.width}: {e}") from None
    width = (STRIP_WIDTH_M if mujoco else float(entry["width"])) if args.width is None else float(args.width)
    where = {"trajectory": str(args.trajectory), "paper": args.paper} | ({"engine": "mujoco"} if mujoco else {})
    _table_rule(poses, jaw_depth, where)
    try:
        ex, pert = execute_seeded(args.engine, poses, float(sc["C_m"]), float(entry["length"]), float(sc["lgb_m"]),
                                  width_m=None if mujoco and args.width is None else width, profile=profile,
                                  seed=args.seed, spread=cfg["experiments"].get("spread"), mu_s=args.mu_s,
                                  mu_k=args.mu_k, mu_right=args.mu_right, jaw_depth_m=jaw_depth,
                                  mu_pp=None if mu_pp is None else float(mu_pp),
                                  resolution=cfg["experiments"].get("resolution"), keep_frames=anim is not None)
    except InfeasibleTrajectory as e:  # refused before anything moved: exit 2, with the status for --json
        raise CliError(str(e), {"status": "infeasible", "failure": str(e), "waypoint": e.waypoint,
                                "pose": list(e.pose), "jaw_tip_below_table_m": e.depth_m,
                                "jaw_depth_m": jaw_depth} | where) from None
    except (TrajectoryError, ExecutionError, ValueError) as e:
        raise CliError(str(e), {"status": "error", "failure": str(e)} | where) from None
    out = ex.summary() | {"trajectory": str(args.trajectory), "paper": args.paper}
    if mujoco:
        out |= {"mu_s": pert.mu_s[0] if pert else args.mu_s,
                "mu_right": pert.mu_s[1] if pert else (args.mu_s if args.mu_right is None else args.mu_right)}
    else:
        out |= {"mu_s": args.mu_s, "mu_k": args.mu_k}
    out |= {"seed": args.seed, "width_m": width, "jaw_depth_m": jaw_depth, "mu_pp": mu_pp}
    if anim is not None:
        if mujoco:  # matplotlib's side view of the ribbon (MuJoCo's renderer needs an OpenGL context)
            n = write_animation(ex.side_frames(), anim, title=f"{Path(args.trajectory).name} on {args.paper} (3D)")
        else:
            n = write_animation(ex.frames(), anim, title=f"{Path(args.trajectory).name} on {args.paper}"
                                                    + ("" if pert is None else f" (seed {args.seed}, left half)"))
        out |= {"animation": str(anim), "animation_frames": n}
    return out


def _print_execute(out: dict) -> None:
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


def _cmd_fold(args: argparse.Namespace) -> dict:
    traj_in = args.trajectory or f"results/trajectories/{args.paper}_{args.crease}.csv"
    check_outputs({"--frames": args.frames, "--animation": args.animation},
                  {"--trajectory": [traj_in, sidecar_of(traj_in)], "--model": args.model, "--config": args.config},
                  folders=("--frames",))
    cfg = config_sections(args.config)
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
    _table_rule(poses, float(cfg["robot"]["jaw"]["depth_m"]), {"trajectory": str(traj), "paper": args.paper})
    if args.mu_k is None:
        args.mu_k = args.mu_s
    if not (0 <= args.mu_k <= args.mu_s):
        raise CliError(f"need 0 <= --mu-k <= --mu-s, got mu_s = {args.mu_s}, mu_k = {args.mu_k}")
    # a trial's draw with the config's spreads, gripper jitter included (as `paperfold execute --seed`)
    pert = seeded_perturbation(args.seed, len(poses), args.mu_s, args.mu_k, cfg["experiments"].get("spread"))
    from paperfold.online.trial import fold_trial  # the closed loop renders and measures with cv2

    try:
        out = fold_trial(poses, meta, papers[args.paper], args.model, closed_loop=not args.open_loop,
                         perturbation=pert, config=cfg, seed=args.seed or 0, frames_dir=frames, animation=gif,
                         profile=sheet_profile(args.paper))
    except ValueError as e:
        raise CliError(str(e)) from None
    return {"paper": args.paper, "crease": args.crease, **out, "seed": args.seed, "mu_s": args.mu_s,
            "mu_k": args.mu_k, "trajectory": str(traj)}


def _print_fold(out: dict) -> None:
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


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The family's commands on the top-level parser's subcommands ``sub``."""
    ex = sub.add_parser(
        "execute",
        help=COMMAND_HELP["execute"],
        description="Runs any trajectory file of the project's format (planner or baseline) on the simulated "
        "robot: the flat sheet gripped at (0, 0), a straight approach to the first waypoint, then the waypoints. "
        "Prints the fold length after an ideal crease, the sliding of the far edge, the spin error and snap "
        "events, and the status (completed, incomplete, no_fold; infeasible: a waypoint puts the gripper's jaw, "
        "robot.jaw.depth_m of the config, below the table, refused with exit status 2). Unperturbed unless --seed "
        "draws a trial's perturbation. Writes nothing but the --animation GIF.",
    )
    ex.add_argument("--trajectory", required=True, type=TRAJECTORY_FILE, help="trajectory CSV (with its sidecar JSON)")
    ex.add_argument("--paper", required=True, help=PAPER_HELP)
    ex.add_argument("--mu-s", type=friction, default=MU_S,
                    help=f"static friction coefficient (default {MU_S})")
    ex.add_argument("--mu-k", type=friction, default=MU_K,
                    help=f"kinetic friction coefficient (default {MU_K})")
    ex.add_argument("--seed", type=seed, default=None, help="draw a trial's perturbation with this seed")
    ex.add_argument("--mu-right", type=friction, default=None,
                    help="--engine mujoco: the table's friction under the sheet's right half (y > w/2; default "
                    "--mu-s): a friction difference between the halves spins the sheet")
    ex.add_argument("--engine", choices=("planar", "mujoco"), default="planar",
                    help="planar: the planar rod (default); mujoco: the 3D shell sheet of docs/referee3d.md (the "
                    "ribbon referee of a rectangle, or with --width the full-width sheet; one friction coefficient, "
                    "--mu-s and --mu-right, or --seed's draw)")
    ex.add_argument("--width", type=positive_length("the width"), default=None, metavar="W",
                    help="the sheet's width [m] (default the paper's): the spin error's w; with --engine mujoco the "
                    "full-width sheet of the width study (a narrow strip: 0.025)")
    add_config(ex, "config file for the papers (default ./config.yaml)")
    ex.add_argument("--animation", default=None, type=output_path(), metavar="FILE.gif",
                    help="also write a GIF of the side view (its directory must exist)")
    add_json(ex, "fold_length_m, sliding_m, snap_events, cpu_seconds, ...")
    ex.set_defaults(func=_cmd_execute, printer=_print_execute)

    fo = sub.add_parser(
        "fold",
        help=COMMAND_HELP["fold"],
        description="Executes a planned trajectory on the simulated sheet in N parts (config online.mpc); after "
        "each part the rendered top-down camera image is measured (perception) and, in closed loop, the next part "
        "is replanned from the shifted start (paper Algorithm 2). Prints the fold length, the sliding measured "
        "and true per step and the replan times. Writes nothing unless --frames or --animation.",
    )
    fo.add_argument("--paper", required=True, help=PAPER_HELP)
    fo.add_argument("--crease", default="half", type=crease, help="'half' or C in metres, as in the trajectory's name")
    mode = fo.add_mutually_exclusive_group()
    mode.add_argument("--closed-loop", action="store_true", default=True, help="replan after each part (default)")
    mode.add_argument("--open-loop", action="store_true", help="the same parts and frames, no replanning")
    fo.add_argument("--trajectory", default=None, type=TRAJECTORY_FILE,
                    help="default results/trajectories/{paper}_{crease}.csv")
    add_model(fo)
    fo.add_argument("--mu-s", type=friction, default=MU_S, help=f"static friction (default {MU_S})")
    fo.add_argument("--mu-k", type=friction, default=None, help="kinetic friction (default: --mu-s)")
    fo.add_argument("--seed", type=seed, default=None,
                    help="draw a trial's perturbation: friction per half, true L_gb, gripper jitter")
    add_config(fo, "config file (default ./config.yaml)")
    fo.add_argument("--frames", default=None, type=_frames_folder, metavar="DIR",
                    help="write each camera frame as DIR/frame_NN.png with the detected far edge, the desired "
                    "end-effector line (solid green, x = C + measured dx) and the crease line (dashed blue, x = C/2) "
                    "(the folder's parent must exist)")
    fo.add_argument("--animation", default=None, type=output_path(), metavar="GIF",
                    help="write the annotated frames as an animated GIF (its folder must exist)")
    add_json(fo, "fold_length_m, sliding_m, steps")
    fo.set_defaults(func=_cmd_fold, printer=_print_fold)
