"""Shared helpers: the repository's fixtures and the `swirl` CLI to compare with."""
from __future__ import annotations

import csv
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
# The repository, when the tests run inside it (for its `swirl` build).
REPO = HERE.parents[2]
# A link to the repository's fixtures; the source distribution holds a copy,
# so the tests run outside the repository too.
FIXTURES = HERE / "fixtures"


def read_csv_demo(path: Path):
    """A CSV demonstration as (states, actions or None, columns), parsed with Python's float."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    body = [r for r in rows[1:] if r]
    if "action" in header:
        ai = header.index("action")
        cols = [c for i, c in enumerate(header) if i != ai]
        states = np.array([[float(v) for i, v in enumerate(r) if i != ai] for r in body])
        actions = np.array([int(r[ai]) for r in body], dtype=np.int64)
    else:
        cols = header
        states = np.array([[float(v) for v in r] for r in body])
        actions = None
    return states, actions, cols


def read_demo_dir(d: Path):
    """Every CSV of a directory in name order, as the CLI expands a directory."""
    files = sorted(p for p in d.iterdir() if p.suffix == ".csv")
    demos = [read_csv_demo(p) for p in files]
    return (
        [s for s, _, _ in demos],
        [a for _, a, _ in demos],
        demos[0][2],
        [str(p) for p in files],
    )


@pytest.fixture(scope="session")
def swirl_bin() -> str:
    """The `swirl` binary: $SWIRL_BIN, else the workspace's release build."""
    env = os.environ.get("SWIRL_BIN")
    if env:
        assert Path(env).is_file(), f"SWIRL_BIN={env} does not exist"
        return env
    p = REPO / "target" / "release" / "swirl"
    if p.is_file():
        return str(p)
    w = shutil.which("swirl")
    if w:
        return w
    pytest.skip("no swirl binary: build it with `cargo build --release -p swirl-cli` or set SWIRL_BIN")


def run_cli(swirl_bin: str, *args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    out = subprocess.run([swirl_bin, *args], capture_output=True, text=True, cwd=cwd)
    assert out.returncode == 0, f"swirl {' '.join(args)} failed: {out.stderr}"
    return out
