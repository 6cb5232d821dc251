"""The commands over the output store: ``lineage`` (a trajectory traced to its network, dataset and shards, every
hash checked; exit status 1 when a link is missing or changed) and ``versions`` (the store's versions by kind)."""

from __future__ import annotations

import argparse
from pathlib import Path

from paperfold.cli.options import COMMAND_HELP, CliError, add_json, input_dir
from paperfold.store import StoreError, format_lineage, format_versions, lineage, list_versions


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


def _cmd_lineage(args: argparse.Namespace) -> dict:
    return lineage(args.trajectory, args.root)


def _print_lineage(out: dict) -> None:
    print(format_lineage(out))


def _lineage_status(out: dict) -> int:
    """1 when a link of the chain is missing or changed."""
    return 1 if not out["ok"] else 0


def _cmd_versions(args: argparse.Namespace) -> dict:
    try:
        return list_versions(args.store, args.results)
    except StoreError as e:
        raise CliError(str(e)) from None


def _print_versions(out: dict) -> None:
    print(format_versions(out))


def add_parser(sub: argparse._SubParsersAction) -> None:
    """The family's commands on the top-level parser's subcommands ``sub``."""
    li = sub.add_parser(
        "lineage",
        help=COMMAND_HELP["lineage"],
        description="Prints the chain trajectory -> manifold tabulation -> network -> dataset -> shards, each with "
        "its version, content hash, config digest, code version and creation time, and checks each file on disk "
        "against the hash its child recorded. Exit status 1 when a link is missing or changed.",
    )
    li.add_argument("trajectory", type=_lineage_target, help="a trajectory CSV, e.g. results/trajectories/A4_half.csv")
    li.add_argument("--root", default=None, type=input_dir("folder"),
                    help="folder the recorded relative paths start from (default: the "
                    "one holding the trajectory's results/)")
    add_json(li)
    li.set_defaults(func=_cmd_lineage, printer=_print_lineage, exit_status=_lineage_status)

    ve = sub.add_parser(
        "versions",
        help=COMMAND_HELP["versions"],
        description="Lists the versioned artifacts in the store ($SNAKEMAKE_OUTPUT_CACHE, default ./store) by "
        "kind, marks those results/ links to now, and shows the config values in which versions of a kind differ.",
    )
    ve.add_argument("--store", default=None, type=input_dir("store folder"),
                    help="the store folder (default $SNAKEMAKE_OUTPUT_CACHE or ./store)")
    ve.add_argument("--results", default="results", type=_results_folder,
                    help="the results folder whose links mark versions in use")
    add_json(ve)
    ve.set_defaults(func=_cmd_versions, printer=_print_versions)
