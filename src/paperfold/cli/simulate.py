"""The simulation commands: ``hang`` (the hanging strip for one lbar), ``measure-lgb`` (L_gb from a hanging test) and
``simulate-point`` (the suspended region's DER equilibrium for one grip position): one solve each, no files."""

from __future__ import annotations

import argparse

from paperfold.cli.options import (
    COMMAND_HELP,
    GRIP_BAR,
    LBAR,
    MAX_ITER,
    MAX_N_EDGES,
    CliError,
    add_config,
    add_json,
    int_at_least,
    number_in,
    positive_length,
    print_fields,
)
from paperfold.lgb import MeasurementError, measure_lgb
from paperfold.manifold.dataset import load_sample_config
from paperfold.manifold.sampling import PointError, simulate_point
from paperfold.rod.cantilever import solve_hanging_strip
from paperfold.rod.statics import SolveError


def _cmd_hang(args: argparse.Namespace) -> dict:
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
    try:
        m = measure_lgb(args.length, args.drop, args.drop_uncertainty)
    except MeasurementError as e:
        raise CliError(str(e)) from None
    return m.as_dict()


def _print_measure_lgb(out: dict) -> None:
    line = f"L_gb = {out['lgb']:.5f} m   (lbar = l / L_gb = {out['lbar']:.4f}, eps = l_h / l = {out['eps']:.4f})"
    print(line)
    if "lgb_std" in out:
        n = len(out["drops"])
        print(f"  mean of {n} drops; spread (sample std) {out['lgb_std']:.5f} m "
              f"({100 * out['lgb_std'] / out['lgb']:.2f} %)")
    print(f"  a +/-{1e3 * out['drop_uncertainty']:g} mm drop reading moves L_gb by "
          f"{100 * out['relative_uncertainty']:.2f} %")


def _cmd_simulate_point(args: argparse.Namespace) -> dict:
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


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The family's commands on the top-level parser's subcommands ``sub``."""
    h = sub.add_parser("hang", help=COMMAND_HELP["hang"])
    h.add_argument("--lbar", type=number_in(*LBAR), required=True,
                   help=f"strip length over L_gb [-], {LBAR[0]:g} to {LBAR[1]:g}")
    h.add_argument("--n-edges", type=int_at_least(2, MAX_N_EDGES), default=200,
                   help=f"DER edges (default 200, at most {MAX_N_EDGES})")
    h.add_argument("--max-iter", type=int_at_least(1, MAX_ITER), default=500,
                   help="limit on the Newton iterations of all load steps together (default 500)")
    add_json(h)
    h.set_defaults(func=_cmd_hang, printer=print_fields)

    m = sub.add_parser(
        "measure-lgb",
        help=COMMAND_HELP["measure-lgb"],
        description="Clamp the sheet horizontally along one edge, let the rest hang, measure the vertical "
        "drop l_h of the free edge below the clamp and the hanging length l. Gives L_gb = l / lbar(l_h / l).",
    )
    m.add_argument("--length", type=positive_length("the hanging length"), required=True, help="hanging length l [m]")
    m.add_argument("--drop", type=positive_length("the drop"), action="append", required=True,
                   help="measured drop l_h [m]; repeat for several measurements")
    m.add_argument("--drop-uncertainty", type=positive_length("the drop's uncertainty"), default=1e-3,
                   help="how well a drop is read [m] (default 0.001)")
    add_json(m, "keys lgb, lbar, eps, ...")
    m.set_defaults(func=_cmd_measure_lgb, printer=_print_measure_lgb)

    sp = sub.add_parser(
        "simulate-point",
        help=COMMAND_HELP["simulate-point"],
        description="Solves the suspended region (docs/design.md section 2) for the grip at (x_bar, z_bar) "
        "[units of L_gb], reached by continuation on the primary branch; prints lambda, alpha, ls_bar and "
        "the forces in units of rho g A L_gb. A position with no valid equilibrium exits non-zero.",
    )
    sp.add_argument("--x-bar", type=number_in(-GRIP_BAR, GRIP_BAR), required=True, help="[L_gb]")
    sp.add_argument("--z-bar", type=number_in(-GRIP_BAR, GRIP_BAR), required=True, help="[L_gb]")
    add_config(sp, "config.yaml whose sampling/simulation sections set the resolution (default: built-in)")
    add_json(sp)
    sp.set_defaults(func=_cmd_simulate_point, printer=print_fields)
