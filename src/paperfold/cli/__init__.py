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

An error is one message on stderr, ``paperfold COMMAND: error: ...``, exit status 2, no traceback: the errors a
command raises for the user (:class:`~paperfold.cli.options.CliError`), and the exceptions a user's input causes
inside the libraries that read it (:data:`INPUT_ERRORS`: a file that is not UTF-8, JSON, YAML or a zip archive, a
file that cannot be opened, a number beyond a float's range), each naming the file where the exception knows it,
else the paths the command was given. Any other exception is a defect of paperfold and keeps its traceback. Numbers
in a message are cut to 4 significant digits and a message to :data:`MESSAGE_LIMIT` characters. ``--json`` prints
strict JSON: a NaN or an infinity is ``null``.

:mod:`~paperfold.cli.options` holds what they share: the option value types, the shared options and the error a
command raises for the user.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pickle
import re
import sys
import zipfile

import yaml

import paperfold
from paperfold.cli.options import COMMAND_HELP, FAMILIES, PATH_TYPES, CliError
from paperfold.provenance import ArtifactError, json_safe

#: the longest message an error prints [characters]; the rest is cut, with the count of what was cut
MESSAGE_LIMIT = 2000
#: the exceptions a user's input causes inside a library that reads it, and what each says of the input
INPUT_ERRORS = {UnicodeDecodeError: "not UTF-8 text", zipfile.BadZipFile: "not a readable .npz or zip archive "
                "(truncated or corrupt)", json.JSONDecodeError: "not valid JSON", yaml.YAMLError: "not valid YAML",
                EOFError: "a truncated file", pickle.UnpicklingError: "not a file paperfold reads",
                OverflowError: "a number beyond the range of a float", OSError: "cannot be read or written"}

# a number of more than 4 significant digits, not part of a path or a name; a run of more than 12 digits
_NUMBER = re.compile(r"(?<![\w./+-])-?(?:\d+\.\d{4,}(?:[eE][+-]?\d+)?|\d{13,}(?:\.\d*)?(?:[eE][+-]?\d+)?)"
                     r"(?![\w/]|\.\w)")


def short_message(text: str) -> str:
    """``text`` with its numbers cut to 4 significant digits, at most :data:`MESSAGE_LIMIT` characters."""
    def cut(m: re.Match) -> str:
        try:
            return f"{float(m.group()):.4g}"
        except OverflowError:
            return m.group()[:8] + "..."
    text = _NUMBER.sub(cut, text)
    if len(text) > MESSAGE_LIMIT:
        text = text[:MESSAGE_LIMIT] + f" ... ({len(text) - MESSAGE_LIMIT} more characters cut)"
    return text


class _Parser(argparse.ArgumentParser):
    """argparse's parser, its error messages (which quote the value given) cut as :func:`short_message`."""

    def error(self, message: str):
        super().error(short_message(message))


def _given_paths(args: argparse.Namespace, parser: argparse.ArgumentParser) -> list[str]:
    """``--option PATH`` for each path the user gave the command (the options typed as files or folders)."""
    sub = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
    cmd = None if sub is None else sub.choices.get(args.command)
    out = []
    for a in getattr(cmd, "_actions", ()):
        if getattr(a.type, "__name__", "") in PATH_TYPES:
            v = getattr(args, a.dest, None)
            for p in v if isinstance(v, list) else [v]:
                if isinstance(p, str):
                    out.append(f"{a.option_strings[0] if a.option_strings else a.dest} {p}")
    return out


def input_error_message(e: BaseException, args: argparse.Namespace, parser: argparse.ArgumentParser) -> str:
    """The message of one of :data:`INPUT_ERRORS`: what is wrong, with the file the exception names, else the
    paths the command was given."""
    kind = next(m for t, m in INPUT_ERRORS.items() if isinstance(e, t))
    if isinstance(e, OSError) and (e.filename2 or e.filename):  # a rename's target, else the file opened
        return f"{e.filename2 or e.filename}: {e.strerror or kind}"
    given = [] if isinstance(e, OverflowError) else _given_paths(args, parser)
    return kind + (f" (in one of the files given: {', '.join(given)})" if given else "") + f": {e}"


def _strict_json(obj) -> str:
    """One line of strict JSON (RFC 8259): a NaN or an infinity is ``null``."""
    return json.dumps(json_safe(obj), allow_nan=False)


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``paperfold`` parser: each subcommand's defaults hold ``func`` (the handler: the parsed arguments to a
    result dict), ``printer`` (the result as text) and, where it is not always 0, ``exit_status``.

    ``command``: only the family of that command is imported and built in full, the other commands are listed with
    their one-line help (a command loads its own family's libraries only; ``paperfold --help`` none); ``None``:
    every family in full."""
    p = _Parser(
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
            print(_strict_json(e.payload))
        print(f"paperfold {args.command}: error: {short_message(str(e))}", file=sys.stderr)
        return 2
    except tuple(INPUT_ERRORS) as e:
        print(f"paperfold {args.command}: error: {short_message(input_error_message(e, args, parser))}",
              file=sys.stderr)
        return 2
    if getattr(args, "json", False):
        print(_strict_json(out))
    else:
        args.printer(out)
    status = getattr(args, "exit_status", None)
    return 0 if status is None else status(out)
