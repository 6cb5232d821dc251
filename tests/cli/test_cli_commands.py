"""The command line's structure: every command has its handler and its printer beside it, in its family's module;
``paperfold --help`` lists every command without importing a family (nor torch, cv2, mujoco, numba, scipy), and a
command imports its own family only."""

import subprocess
import sys

from paperfold.cli import build_parser
from paperfold.cli.options import COMMAND_HELP, FAMILIES


def test_every_command_has_a_handler_and_a_printer_of_its_family():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    families = {f"paperfold.cli.{f}" for f in FAMILIES}
    assert list(sub.choices) == [c for commands in FAMILIES.values() for c in commands]
    for name, parser in sub.choices.items():
        func, printer = parser.get_default("func"), parser.get_default("printer")
        assert callable(func) and callable(printer), name
        assert func.__module__ in families and printer.__module__ in families | {"paperfold.cli.options"}, name


def test_the_listing_is_the_full_parsers_and_a_command_builds_its_own_family():
    """``paperfold --help`` (no family imported) lists the commands as the full parser does, with the help each
    family's parser gives; ``paperfold plan ...`` builds the plan family in full and lists the others."""
    full = build_parser()
    assert build_parser("").format_help() == full.format_help()
    sub = next(a for a in full._actions if a.dest == "command")
    assert {a.dest: a.help for a in sub._choices_actions} == COMMAND_HELP
    lazy = next(a for a in build_parser("plan")._actions if a.dest == "command")
    assert lazy.choices["plan"].get_default("func").__module__ == "paperfold.cli.plan"
    assert lazy.choices["execute"].get_default("func") is None


def test_help_imports_no_family_and_no_heavy_library():
    code = ("import sys\nfrom paperfold.cli import main\nassert main(['--help']) == 0\n"
            "print(sorted(m for m in ('torch', 'cv2', 'mujoco', 'numba', 'scipy', 'pandas', 'paperfold.cli.plan',"
            " 'paperfold.cli.execute', 'paperfold.rod') if m in sys.modules), file=sys.stderr)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "COMMAND" in r.stdout and r.stderr.strip().splitlines()[-1] == "[]", r.stderr
