"""The trajectory CSV and its sidecar as one pair, and the trajectory validated on read.

- a kill at any step of a write leaves, as every reader sees it, the old pair or the new one (hashes matching);
- a CSV that is not its sidecar's (copied over another plan's), a missing, malformed or non-object sidecar: refused,
  by ``read_trajectory`` and by ``execute``, ``verify`` and ``fold`` (exit status 2, both files named);
- every row validated: two waypoints at least, an index that increases strictly, finite values, the grip on or
  above the table, positive crease and lengths; each refusal names the row and the column.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest
from _cli import run_cli, tiny_checkpoint

from paperfold import provenance
from paperfold.trajectory import (
    COLUMNS,
    Trajectory,
    TrajectoryFileError,
    TrajectoryPairError,
    read_trajectory,
    write_trajectory,
)

LGB = 0.048


def _traj(c=0.2, n=12, lift=0.05):
    t = np.linspace(0.0, 1.0, n)
    return Trajectory(x_bar=(0.01 + (c - 0.02) * t) / LGB, z_bar=(0.02 + lift * np.sin(np.pi * t)) / LGB,
                      alpha=np.pi * t, lgb=LGB,
                      meta={"scenario": {"paper": "A4", "crease": "0.2" if c == 0.2 else "half", "C_m": c,
                                         "lgb_m": LGB, "length_m": 0.297}, "method": "test"})


def _sha(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _is_a_pair(path):
    df, meta = read_trajectory(path)  # raises where the CSV is not its sidecar's
    assert meta["csv_sha256"] == _sha(path)
    return meta["scenario"]["C_m"]


class Killed(BaseException):
    """What a kill is to the writer: nothing of it runs after (no ``except Exception`` catches it)."""


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# -- the pair ---------------------------------------------------------------------------------------------------
def test_a_kill_at_any_rename_leaves_the_old_pair_or_the_new(tmp_path, monkeypatch):
    """Whatever the writer's steps, a kill at its k-th rename leaves one pair, old or new, for every k."""
    path = tmp_path / "A4_half.csv"
    real_replace, real_rename = os.replace, os.rename
    calls = {"n": 0}

    def counting(real):
        def f(*a, **k):
            calls["n"] += 1
            if calls["n"] == calls["kill_at"]:
                raise Killed
            return real(*a, **k)
        return f

    seen = set()
    for k in range(1, 10):
        write_trajectory(path, _traj(c=0.297))  # the old pair
        calls.update(n=0, kill_at=k)
        monkeypatch.setattr(os, "replace", counting(real_replace))
        monkeypatch.setattr(os, "rename", counting(real_rename))
        try:
            write_trajectory(path, _traj(c=0.2))  # the new pair, killed at its k-th rename
            killed = False
        except Killed:
            killed = True
        monkeypatch.setattr(os, "replace", real_replace)
        monkeypatch.setattr(os, "rename", real_rename)
        seen.add(_is_a_pair(path))
        if not killed:
            assert _is_a_pair(path) == 0.2
            break
    assert seen == {0.297, 0.2}  # both outcomes were reached
    write_trajectory(path, _traj(c=0.25))
    assert _is_a_pair(path) == 0.25 and _leftovers(tmp_path) == []  # nothing left behind by the killed writes


@pytest.mark.parametrize("step", ["folder", "target", "sidecar", "flushed", "committed", "target moved",
                                  "sidecar moved", "done"])
def test_a_kill_between_any_two_steps_leaves_the_old_pair_or_the_new(tmp_path, monkeypatch, step):
    path = tmp_path / "A4_half.csv"
    write_trajectory(path, _traj(c=0.297))

    def hook(name):
        if name == step:
            raise Killed

    monkeypatch.setattr(provenance, "_PAIR_STEP_HOOK", hook)
    with pytest.raises(Killed):
        write_trajectory(path, _traj(c=0.2))
    monkeypatch.setattr(provenance, "_PAIR_STEP_HOOK", None)
    committed = step in ("committed", "target moved", "sidecar moved", "done")
    # every reader: read_trajectory, verify_artifact (lineage's check), and the next writer
    assert _is_a_pair(path) == (0.2 if committed else 0.297)
    assert provenance.verify_artifact(path) == _sha(path)
    write_trajectory(path, _traj(c=0.25))
    assert _is_a_pair(path) == 0.25 and _leftovers(tmp_path) == []


def test_a_name_with_glob_characters_is_a_pair_too(tmp_path, monkeypatch):
    path = tmp_path / "A4 [half]*.csv"
    write_trajectory(path, _traj(c=0.297))
    monkeypatch.setattr(provenance, "_PAIR_STEP_HOOK", lambda name: (_ for _ in ()).throw(Killed) if name == "flushed"
                        else None)
    with pytest.raises(Killed):
        write_trajectory(path, _traj(c=0.2))
    monkeypatch.setattr(provenance, "_PAIR_STEP_HOOK", None)
    write_trajectory(path, _traj(c=0.25))
    assert _is_a_pair(path) == 0.25 and _leftovers(tmp_path) == []


def test_a_real_sigkill_after_the_commit_point_is_rolled_forward(tmp_path):
    """The writer's process killed by SIGKILL after the commit point, with the CSV moved and the sidecar not yet."""
    path = tmp_path / "A4_half.csv"
    write_trajectory(path, _traj(c=0.297))
    code = textwrap.dedent(f"""
        import os, signal, sys
        import numpy as np
        from paperfold import provenance
        def hook(name):
            if name == "target moved":
                os.kill(os.getpid(), signal.SIGKILL)
        provenance._PAIR_STEP_HOOK = hook
        csv = b"new csv\\n"
        provenance.write_pair({str(path)!r}, {str(path.with_suffix('.json'))!r}, lambda p: p.write_bytes(csv),
                              lambda p: "new sidecar")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, env=os.environ | {"PYTHONPATH": ":".join(
        sys.path)}, check=False)
    assert r.returncode == -9, r.stderr
    assert path.read_bytes() == b"new csv\n"  # the kill left the new CSV beside the old sidecar...
    assert json.loads(path.with_suffix(".json").read_text())["scenario"]["C_m"] == 0.297
    data, side = provenance.read_pair(path, path.with_suffix(".json"))  # ...and a reader sees the new pair
    assert (data, side) == (b"new csv\n", b"new sidecar") and _leftovers(tmp_path) == []


def test_writers_and_readers_at_once_see_whole_pairs(tmp_path):
    """Two writers of one trajectory and a reader, in threads (each takes the folder's lock through its own open
    file, as processes do): every read is a whole pair, and the last write is what stays."""
    import threading

    path = tmp_path / "A4_half.csv"
    write_trajectory(path, _traj(c=0.297))
    errors, reads = [], []

    def writer(c):
        for _ in range(15):
            write_trajectory(path, _traj(c=c))

    def reader():
        for _ in range(40):
            try:
                df, meta = read_trajectory(path)
                reads.append(meta["scenario"]["C_m"])
            except Exception as e:  # noqa: BLE001 -- any failure is the test's
                errors.append(e)

    threads = [threading.Thread(target=writer, args=(c,)) for c in (0.2, 0.25)] + [threading.Thread(target=reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [] and len(reads) == 40 and set(reads) <= {0.297, 0.2, 0.25}
    assert _is_a_pair(path) in (0.2, 0.25) and _leftovers(tmp_path) == []


def test_a_csv_copied_over_another_plans_is_refused(tmp_path):
    a, b = tmp_path / "A4_half.csv", tmp_path / "A4_0.2.csv"
    write_trajectory(a, _traj(c=0.297))
    write_trajectory(b, _traj(c=0.2))
    shutil.copyfile(a, b)
    with pytest.raises(TrajectoryPairError, match="not one pair") as e:
        read_trajectory(b)
    assert str(b) in str(e.value) and str(b.with_suffix(".json")) in str(e.value)


@pytest.mark.parametrize("sidecar, message", [(None, "no sidecar"), ("{not json", "is not JSON"),
                                              ("[1, 2]", "not a JSON object"), ('"text"', "not a JSON object"),
                                              (b"\xff\xfe", "is not JSON"), ('{"scenario": {}}', "no csv_sha256")])
def test_a_missing_or_malformed_sidecar_is_refused(tmp_path, sidecar, message):
    path = tmp_path / "t.csv"
    write_trajectory(path, _traj())
    side = path.with_suffix(".json")
    side.unlink()
    if isinstance(sidecar, bytes):
        side.write_bytes(sidecar)
    elif sidecar is not None:
        side.write_text(sidecar)
    with pytest.raises(TrajectoryPairError, match=message) as e:
        read_trajectory(path)
    assert str(path) in str(e.value) and str(side) in str(e.value)


# -- validation on read -------------------------------------------------------------------------------------------
def _hand_written(path, df, meta):
    """A CSV written by hand with a sidecar that records its hash (so the pair holds and the rows are judged)."""
    df.to_csv(path, index=False)
    meta = dict(meta) | {"csv_sha256": _sha(path)}
    path.with_suffix(".json").write_text(json.dumps(meta))
    return path


def _good(tmp_path):
    path = tmp_path / "good.csv"
    write_trajectory(path, _traj())
    df = pd.read_csv(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    return df, meta


def _one_waypoint(df, meta):
    return df.iloc[:1], meta


def _backwards(df, meta):
    return df.iloc[::-1], meta


def _duplicated(df, meta):
    return pd.concat([df.iloc[:3], df.iloc[2:]]), meta


def _cell(col, row, value):
    def f(df, meta):
        df = df.copy()
        df[col] = df[col].astype(object)
        df.loc[row, col] = value
        return df, meta
    return f


def _scenario(key, value):
    def f(df, meta):
        return df, meta | {"scenario": meta["scenario"] | {key: value}}
    return f


BROKEN = {
    "one waypoint": (_one_waypoint, "1 waypoint"),
    "run backwards": (_backwards, "row 1, column index"),
    "duplicated index": (_duplicated, "row 3, column index"),
    "NaN in z": (_cell("z", 5, np.nan), "row 5, column z"),
    "inf in alpha": (_cell("alpha", 7, np.inf), "row 7, column alpha"),
    "inf in lambda": (_cell("lambda", 2, -np.inf), "row 2, column lambda"),
    "z below the table": (_cell("z", 4, -0.0123456789), "row 4, column z: -0.01235 m"),
    "text in x": (_cell("x", 3, "abc"), "row 3, column x"),
    "negative C_m": (_scenario("C_m", -0.2), "C_m = -0.2"),
    "zero length": (_scenario("length_m", 0), "length_m = 0"),
    "C_m text": (_scenario("C_m", "far"), "C_m"),
    "inf in x": (_cell("x", 1, float("inf")), "row 1, column x: inf"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_a_broken_trajectory_is_refused_naming_the_row_and_the_column(tmp_path, case):
    make, message = BROKEN[case]
    df, meta = make(*_good(tmp_path))
    path = _hand_written(tmp_path / "broken.csv", df, meta)
    with pytest.raises(TrajectoryFileError) as e:
        read_trajectory(path)
    assert message in str(e.value) and str(path) in str(e.value)
    assert len(str(e.value)) < 400  # values cut to a few digits


def test_a_good_hand_written_trajectory_and_a_failed_plans_record_are_read(tmp_path):
    df, meta = _good(tmp_path)
    path = _hand_written(tmp_path / "ok.csv", df, meta)
    assert len(read_trajectory(path)[0]) == len(df)
    empty = _hand_written(tmp_path / "failed.csv", df.iloc[:0], {"status": "failed", "reason": "cannot fold"})
    assert read_trajectory(empty)[0].empty  # a failed plan's record: no path, and why


def test_the_writer_refuses_a_csv_named_like_its_sidecar(tmp_path):
    with pytest.raises(ValueError, match="its own sidecar"):
        write_trajectory(tmp_path / "t.json", _traj())
    assert list(tmp_path.iterdir()) == []


def test_a_sidecar_path_that_is_a_folder_writes_nothing(tmp_path):
    (tmp_path / "t.json").mkdir()
    with pytest.raises(IsADirectoryError, match="t.json is a folder"):
        write_trajectory(tmp_path / "t.csv", _traj())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.json"]  # no orphan CSV, no temporary file


def test_columns_are_the_format(tmp_path):
    df, meta = _good(tmp_path)
    path = _hand_written(tmp_path / "few.csv", df.drop(columns=["qw"]), meta)
    with pytest.raises(TrajectoryFileError, match="missing columns"):
        read_trajectory(path)
    assert set(COLUMNS) == set(df.columns)


# -- the commands -------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return tiny_checkpoint(tmp_path_factory.mktemp("pair_model") / "nfm.pt")


def _mismatched(tmp_path):
    a, b = tmp_path / "A4_half.csv", tmp_path / "A4_0.2.csv"
    write_trajectory(a, _traj(c=0.297))
    write_trajectory(b, _traj(c=0.2))
    shutil.copyfile(a, b)
    return b


@pytest.mark.parametrize("command", ["execute", "verify", "fold"])
def test_execute_verify_and_fold_refuse_a_csv_that_is_not_its_sidecars(tmp_path, model, command):
    b = _mismatched(tmp_path)
    args = {"execute": ["execute", "--trajectory", str(b), "--paper", "A4"],
            "verify": ["verify", "--trajectory", str(b), "--model", str(model), "--points", "2"],
            "fold": ["fold", "--paper", "A4", "--trajectory", str(b), "--model", str(model), "--open-loop"]}[command]
    r = run_cli(*args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr and str(b) in r.stderr and str(b.with_suffix(".json")) in r.stderr


@pytest.mark.parametrize("case", ["one waypoint", "negative C_m", "run backwards", "duplicated index"])
def test_execute_refuses_a_broken_trajectory(tmp_path, case):
    make, message = BROKEN[case]
    df, meta = make(*_good(tmp_path))
    path = _hand_written(tmp_path / "broken.csv", df, meta)
    r = run_cli("execute", "--trajectory", str(path), "--paper", "A4", "--json")
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, (r.stdout, r.stderr)


@pytest.mark.parametrize("case", ["NaN in z", "inf in alpha", "z below the table"])
def test_verify_refuses_a_broken_trajectory_in_any_row(tmp_path, model, case):
    make, message = BROKEN[case]
    df, meta = make(*_good(tmp_path))
    path = _hand_written(tmp_path / "broken.csv", df, meta)
    r = run_cli("verify", "--trajectory", str(path), "--model", str(model), "--points", "2", "--json")
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, (r.stdout, r.stderr)


# -- one table rule -----------------------------------------------------------------------------------------------
def _jaw_trajectory(tmp_path, name, tip_m, depth=0.02, alpha=4.0):
    """A lift that ends with the jaw pointing down (alpha > pi), its tip ``tip_m`` above the table."""
    n = 12
    t = np.linspace(0, 1, n)
    z_end = tip_m - depth * np.sin(alpha)
    z = 0.04 + (z_end - 0.04) * t
    a = 0.3 + (alpha - 0.3) * t
    x = 0.02 + 0.15 * t
    traj = Trajectory(x_bar=x / LGB, z_bar=z / LGB, alpha=a, lgb=LGB,
                      meta={"scenario": {"paper": "A4", "C_m": 0.2, "lgb_m": LGB, "length_m": 0.297}})
    path = tmp_path / name
    write_trajectory(path, traj)
    return path


def test_verify_and_execute_apply_one_table_rule(tmp_path, model):
    """A jaw tip 1.17 mm above the table (inside the 2 mm clearance, pointing down) breaks no rule: verify counts no
    violation (it reports the row as within the clearance) and execute runs it; 1 mm below the table breaks the
    rule for both."""
    def table_violations(z, alpha, depth):  # the rule, written out: the jaw's tip more than 1 um below the table
        return np.flatnonzero(z + depth * np.sin(alpha) < -1e-6)

    above = _jaw_trajectory(tmp_path, "above.csv", 0.00117)
    below = _jaw_trajectory(tmp_path, "below.csv", -0.001)
    reps = {}
    for p in (above, below):
        r = run_cli("verify", "--trajectory", str(p), "--model", str(model), "--points", "2", "--json")
        assert r.returncode == 0, r.stderr
        reps[p.name] = json.loads(r.stdout)["jaw"]
    assert reps["above.csv"]["violations"] == 0 and reps["above.csv"]["within_clearance"] >= 1
    df = pd.read_csv(below)
    n_below = table_violations(df["z"].to_numpy(), df["alpha"].to_numpy(), 0.02).size
    assert reps["below.csv"]["violations"] == n_below >= 1
    r = run_cli("execute", "--trajectory", str(below), "--paper", "A4", "--json")
    assert r.returncode == 2 and json.loads(r.stdout)["status"] == "infeasible", r.stderr
    assert json.loads(r.stdout)["waypoint"] == int(table_violations(df["z"].to_numpy(), df["alpha"].to_numpy(),
                                                                    0.02)[0])
