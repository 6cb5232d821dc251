"""The one config model (paperfold.config): schema generated from it, defaults once, one clear message per bad key
from the CLI and from snakemake alike."""

import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml
from _cli import run_cli

from paperfold.config import ConfigError, default_config, load_config, schema_text

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).parent / "snakemake"

#: (a bad config, the key its message must name, a phrase of the message)
BAD = [
    ("papers:\n  A4: {length: -0.297, width: 0.21, lgb: 0.048}\n", "papers.A4.length", "greater than 0"),
    ("planning:\n  scenarios: [A4_half, XX_half]\n", "planning.scenarios[1]", "not under papers"),
    ("planning:\n  height_penalty: {z_min_m: 0.0, weight: 1.0}\n", "planning.height_penalty", "penalises nothing"),
    ("papers:\n  A4: {length: 0.297, width: 0.21, lgb: 0.048, penalty_ls_bar: -1}\n", "papers.A4.penalty_ls_bar",
     "greater than or equal to 0"),
    ("planning:\n  delta_mm: 0.002\n", "planning.delta_mm", "did you mean 'delta_m'"),
    ("trainig:\n  epochs: 3\n", "trainig", "did you mean 'training'"),
    ("experiments:\n  friction_sweep: [0.1, -0.2]\n", "experiments.friction_sweep[1]", "greater than or equal to 0"),
]


def test_schema_file_is_generated_from_the_model():
    assert (ROOT / "workflow/schemas/config.schema.yaml").read_text() == schema_text(), \
        "regenerate: python -m paperfold.config --write-schema"


def test_config_yaml_states_the_models_defaults():
    """The CLI without a config file plans with what the pipeline uses."""
    assert load_config(ROOT / "config.yaml") == default_config()
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    jsonschema.validate(default_config().as_dict(), schema)


def test_generated_schema_rejects_what_the_model_rejects():
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    for text, _, _ in BAD[:1] + BAD[4:]:
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate({**default_config().as_dict(), **yaml.safe_load(text)}, schema)


def test_overlay_merges_by_section(tmp_path):
    over = tmp_path / "o.yaml"
    over.write_text("sampling: {n_shards: 3}\n")
    cfg = load_config(ROOT / "config.yaml", (over,))
    assert cfg.sampling.n_shards == 3 and cfg.sampling.ls_step == default_config().sampling.ls_step


@pytest.mark.parametrize("text,key,phrase", BAD)
def test_bad_config_one_message_naming_the_key(text, key, phrase, tmp_path):
    with pytest.raises(ConfigError) as e:
        load_config(yaml.safe_load(text))
    assert f"config key {key}:" in str(e.value) and phrase in str(e.value)
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    r = run_cli("plan", "--paper", "A4", "--crease", "half", "--config", str(cfg), "--out", str(tmp_path / "t.csv"))
    assert r.returncode == 2 and f"config key {key}:" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "t.csv").exists()


@pytest.mark.skipif(not SNAKEMAKE.exists(), reason="snakemake not installed")
def test_snakemake_gives_the_same_message(tmp_path):
    cfg = tmp_path / "bad.yaml"
    text, key, phrase = BAD[1]
    cfg.write_text(text)
    r = subprocess.run([str(SNAKEMAKE), "-n", "--configfile", str(cfg)], capture_output=True, text=True, cwd=ROOT)
    out = r.stdout + r.stderr
    assert r.returncode != 0 and f"config key {key}:" in out and phrase in out, out[-2000:]


def test_the_simulated_robots_jaw_default_is_the_configs():
    """Callers of paperfold.referee.planar that pass no config (defaults.JAW_DEPTH_M) get the config's default jaw."""
    from paperfold.defaults import JAW_DEPTH_M

    assert default_config().robot.jaw.depth_m == JAW_DEPTH_M


def test_snap_start_is_derived_not_frozen():
    """The cardboard start is not in config.yaml: it is derived from the trained network when planned."""
    cfg = load_config(ROOT / "config.yaml")
    assert cfg.papers["CB"].start_m is None and cfg.planning.snap_start
