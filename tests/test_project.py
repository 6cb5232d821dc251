"""Project-level checks: CLI entry point, config vs package constants, schema, Snakemake DAG."""

import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from _cli import run_cli, run_cli_process

import paperfold

ROOT = Path(__file__).resolve().parents[1]


def test_cli_help_and_version():
    r = run_cli_process("--help")
    assert r.returncode == 0 and "measure-lgb" in r.stdout
    r = run_cli("--version")
    assert r.returncode == 0 and paperfold.__version__ in r.stdout


def test_cli_unconverged_solve_exits_nonzero():
    r = run_cli_process("hang", "--lbar", "3", "--max-iter", "2")
    assert r.returncode != 0
    assert "no convergence" in r.stderr and "Traceback" not in r.stderr
    ok = run_cli("hang", "--lbar", "3", "--json")
    assert ok.returncode == 0 and '"converged": true' in ok.stdout


def test_cli_bad_input_is_a_message_not_a_traceback():
    r = run_cli("hang", "--lbar", "2", "--n-edges", "2")
    assert r.returncode != 0 and "n_edges" in r.stderr and "Traceback" not in r.stderr
    r = run_cli("hang", "--lbar", "-1")
    assert r.returncode != 0 and "positive" in r.stderr


def test_config_validates_and_schema_rejects_bad_values():
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    cfg = yaml.safe_load((ROOT / "config.yaml").read_text())
    jsonschema.validate(cfg, schema)
    cfg["papers"]["A4"]["lgb"] = -0.048
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(cfg, schema)


@pytest.mark.skipif(shutil.which("snakemake") is None and not (Path(sys.executable).parent / "snakemake").exists(),
                    reason="snakemake not installed")
def test_snakemake_dag_dry_run(tmp_path):
    exe = Path(sys.executable).parent / "snakemake"
    r = subprocess.run([str(exe) if exe.exists() else "snakemake", "-n", "-q", "--directory", str(ROOT), "all"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]


def test_atomic_path_leaves_readable_files_and_nothing_on_failure(tmp_path):
    import os
    import stat

    from paperfold.provenance import atomic_path

    target = tmp_path / "a.txt"
    with atomic_path(target) as tmp:
        tmp.write_text("x")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask  # not mkstemp's private 0600
    try:
        with atomic_path(tmp_path / "b.txt") as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    except RuntimeError:
        pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
