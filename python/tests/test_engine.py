import numpy as np
import pytest

import cbdem
from conftest import SCENE, STEPS


def same(a, b):
    assert list(a) == list(b)
    for name in a:
        if a[name].dtype.kind == "f":
            assert np.array_equal(a[name], b[name], equal_nan=True), name
        else:
            assert np.array_equal(a[name], b[name]), name


def test_chunks_equal_one_advance(whole_engine):
    chunked = cbdem.Engine(cbdem.Scene.load(SCENE))
    # Chunk ends on both sides of the first compactions (step 1427) and right after them.
    for n in (500, 927, 1, 72):
        chunked.advance(n)
    assert chunked.step == whole_engine.step == STEPS
    same(chunked.rows(), whole_engine.rows())
    events = chunked.events()
    same(events, whole_engine.events())
    # The settled force of a compaction is read a step after it, across a chunk's end too.
    compactions = events["kind"] == "compaction"
    assert compactions.sum() >= 2 and np.isfinite(events["settled_fn_n"][compactions]).all()
    a, b = chunked.state(), whole_engine.state()
    for name in ("x", "y", "r", "compactions", "stress", "vx", "vy"):
        assert np.array_equal(a[name], b[name]), name


def test_engine_equals_the_run(whole_engine, cli_run):
    rows = whole_engine.rows()
    assert np.array_equal(rows["compressive_step"], np.arange(1, STEPS + 1))
    for name, text in whole_engine.csv_files().items():
        assert text == (cli_run / name).read_text(), name
    last = cbdem.load(cli_run).state()
    now = whole_engine.state()
    assert np.array_equal(now["compactions"], last["compactions"])
    assert np.array_equal(now["x"], last["x"])


def test_engine_state_band_and_frame(whole_engine):
    state = whole_engine.state()
    assert state["compressive_step"] == STEPS
    assert state["compactions"].sum() == whole_engine.rows()["compactions"][-1]
    band = whole_engine.band()
    assert {"arms", "limbs", "onset", "limb_gamma_deg", "arm_gamma_deg"} <= set(band)
    image = whole_engine.frame(width=400)
    assert image.dtype == np.uint8 and image.shape[1:] == (400, 3)


def test_engine_refuses_past_the_scene():
    e = cbdem.Engine(cbdem.Scene.load(SCENE).with_({"loading.compressive_steps": 20}))
    assert e.advance(0) == 0 and e.state()["compressive_step"] == 0
    assert e.advance(15) == 15
    with pytest.raises(ValueError, match="loading.compressive_steps"):
        e.advance(6)
    # The refused advance changed nothing.
    assert e.advance(5) == 20 and len(e.rows()["compressive_step"]) == 20
