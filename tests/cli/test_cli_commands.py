"""The command line's structure: every command has its handler and its printer beside it, and parsing imports none
of the heavy optional libraries (torch, cv2, mujoco), which the commands that use them import when they run."""

import subprocess
import sys

from paperfold.cli.main import FAMILIES, build_parser


def test_every_command_has_a_handler_and_a_printer_of_its_family():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    families = {f.__name__ for f in FAMILIES}
    for name, parser in sub.choices.items():
        func, printer = parser.get_default("func"), parser.get_default("printer")
        assert callable(func) and callable(printer), name
        assert func.__module__ in families and printer.__module__ in families | {"paperfold.cli.options"}, name


def test_help_imports_no_heavy_optional_library():
    code = ("import sys\nfrom paperfold.cli.main import main\nassert main(['--help']) == 0\n"
            "print(sorted(m for m in ('torch', 'cv2', 'mujoco') if m in sys.modules), file=sys.stderr)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "COMMAND" in r.stdout and r.stderr.strip().splitlines()[-1] == "[]", r.stderr
