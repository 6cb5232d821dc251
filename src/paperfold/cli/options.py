"""What the command families share: the error a command raises for the user, the option value types (a bad
value is an argparse error naming the option, exit status 2, before any work starts), the files the options name,
the shared options (the scenario options as a parent parser; ``--config``, ``--model``, ``--json``), the config
sections the commands read, and the one-field-a-line printer of the commands without a printer of their own."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable
from pathlib import Path

from paperfold.config import ConfigError, load_config
from paperfold.defaults import PENALTY_LS_BAR

#: the command families (modules of :mod:`paperfold.cli`), in the order ``paperfold --help`` lists them, each with
#: its commands
FAMILIES = {
    "simulate": ("hang", "measure-lgb", "simulate-point"),
    "plan": ("verify", "query", "plan", "baseline"),
    "execute": ("execute", "fold"),
    "camera": ("calibrate-camera", "measure"),
    "store": ("lineage", "versions"),
}
#: each command's one-line help: ``paperfold --help`` lists every command without importing a family's library
COMMAND_HELP = {
    "hang": "solve the hanging strip (clamped horizontally, own weight) for one lbar",
    "measure-lgb": "L_gb of a paper from a hanging test",
    "simulate-point": "DER equilibrium of the suspended region for one grip position (nondimensional)",
    "verify": "re-solve the DER along a trajectory and report the network's errors there",
    "query": "the neural force manifold at a grip position (or a CSV of them)",
    "plan": "plan a folding trajectory over the neural force manifold",
    "baseline": "a baseline folding trajectory (intuitive half circle, or the SOTA static planner)",
    "execute": "execute a trajectory on the simulated sheet (a whole paper on a table with Coulomb friction)",
    "fold": "fold on the simulated robot with the simulated camera: the paper's open or closed loop (MPC)",
    "calibrate-camera": "the camera's intrinsics and pose above the table from images of a printed ChArUco board",
    "measure": "the paper's far edge on the table from one camera frame (perception through a calibrated camera)",
    "lineage": "trace a trajectory to its manifold tabulation, network, dataset and shards; check every hash",
    "versions": "the versions in the output store, with the config values in which they differ",
}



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
        raise argparse.ArgumentTypeError(f"not a number: {text[:40]!r}" + ("..." if len(text) > 40 else "")) from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text}")
    return v


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:  # a text of more than 4300 digits too (Python's limit on an int's digits)
        raise argparse.ArgumentTypeError(f"not an integer: {text[:40]!r}" + ("..." if len(text) > 40 else "")) from None


#: the ranges of the number options (docs/cli.md, "Exit statuses, bounds and JSON"): physical for a quantity
#: with a unit, and within what 24 GiB of memory holds for a size (most far below)
LENGTH_M = (1e-4, 10.0)  # a paper's length, width, L_gb, crease distance, board square [m]
TABLE_M = 10.0  # a position on the table, |x|, |y| [m]
GRIP_BAR = 1000.0  # a grip coordinate |x_bar|, |z_bar| [L_gb]
LBAR = (1e-3, 1000.0)  # a strip's length over L_gb [-]
FRICTION = 10.0  # a friction coefficient [-]
PENALTY_LS_BAR_MAX = 1000.0  # [L_gb]
ERROR_PX_MAX = 1e4  # a reprojection error limit [px]
SEED_MAX = 2**32 - 1
MAX_ITER = 1_000_000  # Newton iterations
MAX_N_EDGES = 100_000  # DER edges of a strip (a few hundred bytes each)
MAX_POINTS = 10_000  # DER solves along a trajectory
MAX_BOARD_SQUARES = 100  # squares of a ChArUco board along each side

#: the ``__name__`` of the option types that name files or folders (:func:`paperfold.cli.main` names them in the
#: message of an input it cannot read)
PATH_TYPES = frozenset({"input_file", "input_dir", "output_file", "output_dir", "_lineage_target", "_results_folder"})


def number_in(low: float, high: float, unit: str = "", low_open: bool = False) -> Callable[[str], float]:
    """The type of a number option in ``[low, high]`` (``(low, high]`` with ``low_open``); ``unit`` for the message."""
    def bounded(text: str) -> float:
        v = _float(text)
        if not ((v > low if low_open else v >= low) and v <= high):
            sign = "positive, " if low > 0 or (low == 0 and low_open) else "non-negative, " if low == 0 else ""
            raise argparse.ArgumentTypeError(f"must be {sign}{'above' if low_open else 'from'} {low:g} to {high:g}"
                                             f"{unit}, got {text}")
        return v

    bounded.__name__ = "number_in"
    return bounded


def finite_float(text: str) -> float:
    """A finite number (no nan, no inf)."""
    return _float(text)


def positive_float(text: str) -> float:
    """A finite number > 0."""
    v = _float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return v


def positive_length(what: str) -> Callable[[str], float]:
    """The type of an option giving a length [m]: a number in :data:`LENGTH_M`."""
    def length(text: str) -> float:
        v = _float(text)
        if not LENGTH_M[0] <= v <= LENGTH_M[1]:
            raise argparse.ArgumentTypeError(f"{what} must be a positive length from {LENGTH_M[0]:g} to "
                                             f"{LENGTH_M[1]:g} m, got {text}")
        return v

    length.__name__ = "positive_length"
    return length


def non_negative_float(text: str) -> float:
    """A finite number >= 0."""
    v = _float(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def int_at_least(low: int, high: int | None = None) -> Callable[[str], int]:
    """The type of an integer option whose smallest allowed value is ``low`` (and largest ``high``)."""
    def at_least(text: str) -> int:
        v = _int(text)
        if v < low:
            what = {0: "a non-negative integer", 1: "a positive integer"}.get(low, f"an integer >= {low}")
            raise argparse.ArgumentTypeError(f"must be {what}, got {text}")
        if high is not None and v > high:
            raise argparse.ArgumentTypeError(f"must be at most {high}, got {text}")
        return v

    at_least.__name__ = f"int_at_least_{low}"
    return at_least


non_negative_int = int_at_least(0)
positive_int = int_at_least(1)
seed = int_at_least(0, SEED_MAX)
friction = number_in(0.0, FRICTION)


def crease(text: str) -> str:
    """``half``, or the crease's distance C [m] from the gripped edge: a length in :data:`LENGTH_M`."""
    if text != "half":
        try:
            positive_length("C")(text)
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"must be 'half' or a distance from {LENGTH_M[0]:g} to {LENGTH_M[1]:g} m, "
                                             f"got {text!r}") from None
    return text


def input_file(what: str, hint: str = "") -> Callable[[str], str]:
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


def input_dir(what: str) -> Callable[[str], str]:
    """The type of an option naming a folder to read: it must exist and be a folder."""
    def existing(text: str) -> str:
        if not text or not Path(text).is_dir():
            raise argparse.ArgumentTypeError(f"no such {what} {text!r} (a folder that exists)")
        return text

    existing.__name__ = "input_dir"
    return existing


def output_path(directory: bool = False) -> Callable[[str], str]:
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


def _real(p) -> str:
    return os.path.realpath(os.fspath(p))


def _same(a, b) -> bool:
    """The same file: one resolved path (through links), or one inode (a hard link)."""
    if _real(a) == _real(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_outputs(outputs: dict, inputs: dict | None = None, *, pairs: tuple[str, ...] = (),
                  folders: tuple[str, ...] = ()) -> None:
    """Refuse (:class:`CliError`, exit status 2, before anything is written or any folder created) the outputs of a
    command that would overwrite something or write where the user did not say: every command that writes calls
    this first (docs/provenance.md, "Outputs never overwrite inputs").

    ``outputs``: option name -> path to write (``None``: not given); ``inputs``: option name -> a path or a list of
    paths the command reads (``None``: not given); ``pairs``: the outputs that are trajectory CSVs, written with a
    sidecar ``.json`` beside them; ``folders``: the outputs that are folders. Refused: an output whose folder does not
    exist as written (``new/../x.csv`` would create ``new/``), a file output that is an existing folder (a folder
    output that is an existing file), an output that is one of the inputs (compared through links and hard links)
    or another output, and a trajectory whose sidecar would be itself (``--out X.json``), one of the inputs or
    another output, or an existing folder.
    """
    ins = []
    for opt, v in (inputs or {}).items():
        for p in ([] if v is None else v if isinstance(v, list | tuple) else [v]):
            ins.append((opt, p))
    outs = [(opt, p) for opt, p in outputs.items() if p is not None]
    written = []
    for opt, p in outs:
        text = os.fspath(p)
        parent = os.path.dirname(text) or "."
        if not os.path.isdir(parent):
            raise CliError(f"{opt} {text}: its folder {parent}/ does not exist as written (a folder is not created, "
                           "nor through '..'); nothing was run or written")
        if opt in folders:
            if os.path.exists(text) and not os.path.isdir(text):
                raise CliError(f"{opt} {text}: exists and is not a folder; nothing was run or written")
        elif os.path.isdir(text):
            raise CliError(f"{opt} {text}: is a folder, not a file name; nothing was run or written")
        written.append((opt, Path(text), opt))
        if opt in pairs:
            side = Path(text).with_suffix(".json")
            if _real(side) == _real(text):
                raise CliError(f"{opt} {text}: its sidecar would be {side} itself and overwrite the trajectory; "
                               "name the trajectory .csv; nothing was run or written")
            if side.is_dir():
                raise CliError(f"{opt} {text}: its sidecar {side} is a folder; nothing was run or written")
            written.append((f"the sidecar of {opt}", side, opt))
    for what, path, opt in written:
        for iopt, ip in ins:
            if _same(path, ip):
                raise CliError(f"{what} {path} is the command's input {iopt} {ip}: it would be overwritten; give "
                               "another path; nothing was run or written")
    for i, (what, path, opt) in enumerate(written):
        for what2, path2, opt2 in written[i + 1:]:
            if opt2 != opt and _same(path, path2):
                raise CliError(f"{what} and {what2} are one file, {path}; nothing was run or written")


def trajectory_output(text: str) -> str:
    """The type of a trajectory CSV to write (:func:`output_path`), whose sidecar ``.json`` is not a folder."""
    output_path()(text)
    side = Path(text).with_suffix(".json")
    if side.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: its sidecar {side} is a folder (nothing was run or written)")
    return text


trajectory_output.__name__ = "output_file"


#: not a string, so that argparse does not check it when the option is not given (the command says what is missing,
#: after what the user did give: a config error comes first)
DEFAULT_MODEL = Path("results/model/nfm.pt")
MODEL_FILE = input_file("model file", "train one: snakemake -j2 results/model/nfm.pt")
TRAJECTORY_FILE = input_file("trajectory file", "plan one: snakemake -j2 results/trajectories/A4_half.csv")
CONFIG_FILE = input_file("config file")
PAPER_HELP = "a paper of the config (A4, US, CB, OR, ...)"


def scenario_options() -> argparse.ArgumentParser:
    """The parent parser of the commands that make a trajectory for a paper and crease (``plan``, ``baseline``):
    the scenario, the config, the trajectory to write and ``--json``."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--paper", help=PAPER_HELP)
    p.add_argument("--crease", default="half", type=crease,
                   help="'half' (C = the paper's length) or C in metres (default half)")
    p.add_argument("--lgb", type=positive_length("L_gb"), help="L_gb [m] of a paper not in the config (with --length)")
    p.add_argument("--length", type=positive_length("length"),
                   help="length [m] of a paper not in the config (with --lgb)")
    p.add_argument("--penalty-ls-bar", type=number_in(0.0, PENALTY_LS_BAR_MAX), default=None,
                   help="l_s penalty threshold of the paper (default: its config entry's penalty_ls_bar, "
                        f"else {PENALTY_LS_BAR}; 0: no penalty region)")
    p.add_argument("--config", default=None, type=CONFIG_FILE,
                   help="config file for papers/planning/robot (default ./config.yaml)")
    p.add_argument("--out", default=None, type=trajectory_output,
                   help="trajectory CSV to write (a sidecar .json goes beside it)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (points, cost, max_lambda, plan_seconds, start, goal, out, ...)")
    return p


# the options a command adds among its own, where its usage lists them (a parent parser's options come first)
def add_config(p: argparse.ArgumentParser, help: str) -> None:
    """``--config FILE``: a config file that exists (default None: ./config.yaml, else the defaults)."""
    p.add_argument("--config", default=None, type=CONFIG_FILE, help=help)


def add_model(p: argparse.ArgumentParser) -> None:
    """``--model FILE``: a trained network (default results/model/nfm.pt)."""
    p.add_argument("--model", default=DEFAULT_MODEL, type=MODEL_FILE,
                   help="trained network (default %(default)s)")


def add_json(p: argparse.ArgumentParser, keys: str | None = None) -> None:
    """``--json``: print the command's result as one JSON object (``keys``: the help's list of its keys)."""
    p.add_argument("--json", action="store_true",
                   help="print one JSON object" + ("" if keys is None else f" ({keys})"))


def config_sections(path: str | Path | None) -> dict:
    """papers/planning/robot/online/experiments of a config file (default ./config.yaml, else the defaults),
    validated by :func:`paperfold.config.load_config` as the Snakefile validates it."""
    if path is None and Path("config.yaml").is_file():
        path = "config.yaml"
    try:
        cfg = load_config(path).as_dict()
    except ConfigError as e:
        raise CliError(str(e)) from None
    return {k: cfg[k] for k in ("papers", "planning", "robot", "online", "experiments")}


def print_fields(out: dict) -> None:
    """A result one field a line, ``key: value``."""
    for k, v in out.items():
        print(f"{k}: {v}")
