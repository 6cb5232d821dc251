"""A test's hand edit of a trajectory CSV, kept a pair: its sidecar made to record the edited CSV's hash (as a
planner would have written it), so that a reader judges the rows, not the pair."""

import hashlib
import json
from pathlib import Path


def reseal(path) -> Path:
    path = Path(path)
    side = path.with_suffix(".json")
    meta = json.loads(side.read_text())
    meta["csv_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    side.write_text(json.dumps(meta))
    return path
