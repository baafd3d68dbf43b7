"""Runs the tests share: the small model's first 1500 compressive steps (its first
compactions come at about step 1427) by the command line and by Python."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

import cbdem

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenarios" / "small_k2.toml"
STEPS = 1500
FRAMES_EVERY = 500


def cli_binary():
    """The command line built from this checkout: CBDEM_BIN, else the cargo target's."""
    candidates = [os.environ.get("CBDEM_BIN")]
    target = os.environ.get("CARGO_TARGET_DIR")
    if target:
        candidates.append(str(Path(target) / "release" / "cbdem"))
    candidates.append(str(REPO / "target" / "release" / "cbdem"))
    for c in candidates:
        if c and Path(c).is_file() and os.access(c, os.X_OK):
            return c
    message = "no cbdem binary: build it (cargo build --release) or set CBDEM_BIN"
    if os.environ.get("CI"):
        pytest.fail(message)
    pytest.skip(message)


@pytest.fixture(scope="session")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "cli"
    subprocess.run(
        [cli_binary(), "run", str(SCENE), "--steps", str(STEPS), "--frames-every",
         str(FRAMES_EVERY), "--out", str(out), "--quiet"],
        check=True,
    )
    return out


@pytest.fixture(scope="session")
def py_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "py"
    return cbdem.run(cbdem.Scene.load(SCENE), out=out, steps=STEPS,
                     frames_every=FRAMES_EVERY, progress=False)


@pytest.fixture(scope="session")
def whole_engine():
    e = cbdem.Engine(cbdem.Scene.load(SCENE))
    e.advance(STEPS)
    return e
