"""Run the `paperfold` command line as a user would, in a subprocess."""

import subprocess
import sys


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paperfold.cli", *args], capture_output=True, text=True, check=False)
