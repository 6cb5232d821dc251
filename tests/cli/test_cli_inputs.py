"""Bad input ends in a message, never a traceback: every number and path option of every `paperfold` command, each
given a bad value, exits with status 2 and a message that names the option (argparse refuses it before any work).

The other arguments of each case are good ones (a real trajectory and a real, small network), so the bad value is
the only thing wrong: code that let it through to the work would fail somewhere inside it instead.
"""

import pytest
from _cli import tiny_checkpoint

from paperfold.cli import build_parser, main

#: per command, arguments that are fine on their own: {traj}, {model}, {csv}, {file}, {tmp} (shared files) and
#: {case} (a folder of each case's own) are filled in below
BASE = {
    "hang": ["--lbar", "1.2"],
    "measure-lgb": ["--length", "0.2", "--drop", "0.05"],
    "simulate-point": ["--x-bar", "0.6", "--z-bar", "0.4"],
    "verify": ["--trajectory", "{traj}", "--model", "{model}", "--points", "2"],
    "query": ["--model", "{model}", "--x-bar", "0.6", "--z-bar", "0.4"],
    "plan": ["--paper", "A4", "--model", "{model}"],
    "baseline": ["--method", "intuitive", "--paper", "A4"],
    "execute": ["--trajectory", "{traj}", "--paper", "A4"],
    "fold": ["--paper", "A4", "--trajectory", "{traj}", "--model", "{model}", "--open-loop"],
    "lineage": ["{traj}"],
    "versions": ["--store", "{tmp}"],
    "calibrate-camera": ["--images", "{file}", "--board-origin-m", "0.25", "0.08", "--out", "{case}/camera.yaml"],
    "measure": ["--image", "{file}", "--camera", "{file}"],
}
MISSING = "{case}/missing.file"
NO_DIR = "{case}/no/such/folder/out"
SCENARIO = [("--crease", "-0.1"), ("--lgb", "-0.05"), ("--length", "0"), ("--penalty-ls-bar", "-1"),
            ("--config", MISSING), ("--out", NO_DIR + ".csv")]
#: (command, option, bad value, arguments that replace the command's BASE ones, if any)
CASES = [
    ("hang", "--lbar", "0", None),
    ("hang", "--n-edges", "0", None),
    ("hang", "--max-iter", "-1", None),
    ("measure-lgb", "--length", "-0.2", ["--drop", "0.05"]),
    ("measure-lgb", "--drop", "-0.01", ["--length", "0.2"]),
    ("measure-lgb", "--drop-uncertainty", "-0.001", None),
    ("simulate-point", "--x-bar", "nan", ["--z-bar", "0.4"]),
    ("simulate-point", "--z-bar", "inf", ["--x-bar", "0.6"]),
    ("simulate-point", "--config", MISSING, None),
    ("verify", "--trajectory", MISSING, ["--model", "{model}"]),
    ("verify", "--model", MISSING, ["--trajectory", "{traj}"]),
    ("verify", "--points", "-1", ["--trajectory", "{traj}", "--model", "{model}"]),
    ("verify", "--config", MISSING, None),
    ("verify", "--out", NO_DIR + ".json", None),
    ("query", "--model", MISSING, ["--x-bar", "0.6", "--z-bar", "0.4"]),
    ("query", "--x-bar", "nan", ["--model", "{model}", "--z-bar", "0.4"]),
    ("query", "--z-bar", "-inf", ["--model", "{model}", "--x-bar", "0.6"]),
    ("query", "--input", MISSING, ["--model", "{model}", "--output", "{case}/preds.csv"]),
    ("query", "--output", NO_DIR + ".csv", ["--model", "{model}", "--input", "{csv}"]),
    *[("plan", o, v, None) for o, v in SCENARIO],
    ("plan", "--model", MISSING, ["--paper", "A4"]),
    ("plan", "--grid", NO_DIR + ".npz", None),
    ("plan", "--cache-dir", "{file}", None),
    ("plan", "--sheet-manifold", MISSING, ["--paper", "A4", "--objective", "sheet"]),
    ("plan", "--liftoff", MISSING, ["--paper", "A4", "--objective", "sheet"]),
    ("plan", "--objective", "lambda", None),
    *[("baseline", o, v, None) for o, v in SCENARIO],
    ("execute", "--trajectory", MISSING, ["--paper", "A4"]),
    ("execute", "--mu-s", "-0.1", None),
    ("execute", "--mu-k", "nan", None),
    ("execute", "--seed", "-1", None),
    ("execute", "--engine", "bullet", None),
    ("execute", "--mu-right", "-0.2", None),
    ("execute", "--width", "0", None),
    ("execute", "--config", MISSING, None),
    ("execute", "--animation", NO_DIR + ".gif", None),
    ("fold", "--crease", "abc", None),
    ("fold", "--trajectory", MISSING, ["--paper", "A4", "--model", "{model}"]),
    ("fold", "--model", MISSING, ["--paper", "A4", "--trajectory", "{traj}"]),
    ("fold", "--mu-s", "-1", None),
    ("fold", "--mu-k", "-0.5", None),
    ("fold", "--seed", "-3", None),
    ("fold", "--config", MISSING, None),
    ("fold", "--frames", NO_DIR, None),
    ("fold", "--animation", NO_DIR + ".gif", None),
    ("lineage", "trajectory", MISSING, []),
    ("lineage", "--root", MISSING, None),
    ("versions", "--store", MISSING, []),
    ("versions", "--results", "{file}", None),
    ("calibrate-camera", "--images", MISSING, ["--board-origin-m", "0.25", "0.08", "--out", "{case}/camera.yaml"]),
    ("calibrate-camera", "--square-m", "0", None),
    ("calibrate-camera", "--board", "100000x100000", None),
    ("calibrate-camera", "--marker-m", "-0.02", None),
    ("calibrate-camera", "--board-origin-m", "nan", ["--images", "{file}", "--out", "{case}/camera.yaml"]),
    ("calibrate-camera", "--intrinsics", MISSING, None),
    ("calibrate-camera", "--max-error-px", "0", None),
    ("calibrate-camera", "--out", NO_DIR + ".yaml", ["--images", "{file}", "--board-origin-m", "0.25", "0.08"]),
    ("measure", "--image", MISSING, ["--camera", "{file}"]),
    ("measure", "--camera", MISSING, ["--image", "{file}"]),
    ("measure", "--reference", MISSING, None),
    ("measure", "--config", MISSING, None),
]
#: the options that name files or folders (argparse cannot tell them from other text)
PATH_OPTIONS = {"--config", "--trajectory", "--model", "--out", "--input", "--output", "--grid", "--sheet-manifold",
                "--liftoff", "--cache-dir", "--animation", "--frames", "--root", "--store", "--results", "trajectory", "--images",
                "--intrinsics", "--image", "--camera", "--reference"}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli_inputs")
    traj = tmp / "A4_half_intuitive.csv"
    assert main(["baseline", "--method", "intuitive", "--paper", "A4", "--out", str(traj), "--json"]) == 0
    csv = tmp / "points.csv"
    csv.write_text("x_bar,z_bar\n0.6,0.4\n")
    afile = tmp / "a_file"
    afile.write_text("x")
    return {"traj": traj, "model": tiny_checkpoint(tmp / "nfm.pt"), "csv": csv, "file": afile, "tmp": tmp}


def test_the_sweep_covers_every_command_and_every_number_and_path_option():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    swept = {(c, o) for c, o, _, _ in CASES}
    assert set(sub.choices) == set(BASE) == {c for c, _ in swept}
    for name, parser in sub.choices.items():
        for a in parser._actions:
            opt = a.option_strings[0] if a.option_strings else a.dest
            if a.choices is None and (opt in PATH_OPTIONS or a.type not in (None, str)):
                assert (name, opt) in swept, f"paperfold {name} {opt} is not in the sweep"


@pytest.mark.parametrize("command, option, bad, args", CASES, ids=[f"{c} {o} {v}" for c, o, v, _ in CASES])
def test_a_bad_value_is_a_message_naming_the_option(files, tmp_path, capsys, command, option, bad, args):
    args = BASE[command] if args is None else args
    fill = {k: str(v) for k, v in files.items()} | {"case": str(tmp_path)}
    bad_args = [bad.format(**fill)] if option == "trajectory" else [option, bad.format(**fill)]
    argv = [command, *(a.format(**fill) for a in args), *bad_args]
    try:
        status = main(argv)
    except SystemExit as e:  # argparse's refusal
        status = e.code
    except Exception as e:  # what the user would see as a traceback
        pytest.fail(f"paperfold {' '.join(argv)}: raised {type(e).__name__}: {e}")
    err = capsys.readouterr().err
    assert status == 2, (argv, status, err)
    assert "Traceback" not in err and option in err, (argv, err)
    assert not (tmp_path / "no").exists()  # nothing was written (or created) where it could not go
