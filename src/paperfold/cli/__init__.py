"""The ``paperfold`` command line, one module per command family, each holding its commands' parsers, handlers and
printers (``add_parser`` puts them on the top-level parser). This module is the entry point (``paperfold``,
``python -m paperfold.cli``): the top-level parser (``--version`` and one subcommand per command), the switch
between ``--json`` and the command's printer, and the exit status (0; 2 for a bad argument or an error the user
can act on, printed without a traceback; a command's own ``exit_status``).
The families group the commands by what they share:

- :mod:`~paperfold.cli.simulate`: ``hang``, ``measure-lgb``, ``simulate-point``: one solve each, no files;
- :mod:`~paperfold.cli.plan`: ``verify``, ``query``, ``plan``, ``baseline``: the trained network and the scenario
  of a paper and crease;
- :mod:`~paperfold.cli.execute`: ``execute``, ``fold``: a trajectory run on the simulated sheet, the table's
  friction and a trial's perturbation;
- :mod:`~paperfold.cli.camera`: ``calibrate-camera``, ``measure``: the camera file and OpenCV's images;
- :mod:`~paperfold.cli.store`: ``lineage``, ``versions``: the output store.

:mod:`~paperfold.cli.options` holds what they share: the option value types, the shared options and the error a
command raises for the user.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys

import paperfold
from paperfold.cli.options import COMMAND_HELP, FAMILIES, CliError
from paperfold.provenance import ArtifactError


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``paperfold`` parser: each subcommand's defaults hold ``func`` (the handler: the parsed arguments to a
    result dict), ``printer`` (the result as text) and, where it is not always 0, ``exit_status``.

    ``command``: only the family of that command is imported and built in full, the other commands are listed with
    their one-line help (a command loads its own family's libraries only; ``paperfold --help`` none); ``None``:
    every family in full."""
    p = argparse.ArgumentParser(
        prog="paperfold",
        description="Neural force manifolds for single-arm robotic paper folding: "
        "DER simulation, calibration and planning.",
    )
    p.add_argument("--version", action="version", version=f"paperfold {paperfold.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for family, commands in FAMILIES.items():
        if command is None or command in commands:
            importlib.import_module(f"paperfold.cli.{family}").add_parser(sub)
        else:
            for name in commands:
                sub.add_parser(name, help=COMMAND_HELP[name])
    return p


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit status (2: a bad argument or an error the user can act on)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # the command is the first word that is not an option (the top level has no option that takes a value)
    parser = build_parser(next((a for a in argv if not a.startswith("-")), ""))
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse's message is printed; --help and --version end here too, with 0
        return int(e.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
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
        args.printer(out)
    status = getattr(args, "exit_status", None)
    return 0 if status is None else status(out)
