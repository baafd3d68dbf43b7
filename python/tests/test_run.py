import csv
import struct

import numpy as np
import pytest

import cbdem
from conftest import FRAMES_EVERY, SCENE, STEPS

FILES = ["stress_strain.csv", "events.csv", "tip.csv"]


def test_python_run_equals_cli_run_byte_for_byte(cli_run, py_run):
    # Only a run with compactions and breaks compares anything of the physics.
    events = py_run.events
    assert (events["kind"] == "compaction").sum() >= 2
    assert (events["kind"] == "break_tension").sum() >= 2
    for name in FILES:
        assert (py_run.dir / name).read_bytes() == (cli_run / name).read_bytes(), name


def test_run_writes_the_cli_folder(cli_run, py_run):
    def listing(d):
        return sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.name != ".cbdem.lock")
    assert listing(py_run.dir) == listing(cli_run)
    # resolved.toml is a scene that reruns the run: the same scene, its length the run's.
    ran = cbdem.Scene.load(py_run.dir / "resolved.toml")
    assert ran.to_toml() == cbdem.Scene.load(SCENE).with_({"loading.compressive_steps": STEPS,
                                                           "output.frames_every": FRAMES_EVERY}).to_toml()


def test_load_reads_what_run_wrote(py_run):
    run = cbdem.load(py_run.dir)
    with open(run.dir / "stress_strain.csv", newline="") as f:
        table = list(csv.DictReader(f))
    ss = run.stress_strain
    assert list(ss) == list(table[0])
    assert len(ss["compressive_step"]) == len(table)
    for name, column in ss.items():
        assert np.array_equal(column, [float(r[name]) for r in table]), name
    assert ss["compressive_step"].dtype == np.int64
    with open(run.dir / "events.csv", newline="") as f:
        events = list(csv.DictReader(f))
    ev = run.events
    assert list(ev["kind"]) == [e["kind"] for e in events]
    assert list(ev["trigger"]) == [e["trigger"] for e in events]
    assert np.array_equal(ev["time_step"], [int(e["time_step"]) for e in events])

    s = run.summary
    assert s["status"] == run.status == "complete"
    assert s["compressive_steps"] == STEPS
    assert s["compactions"] == ss["compactions"][-1] > 0

    assert run.steps == list(range(FRAMES_EVERY, STEPS + 1, FRAMES_EVERY))
    last = run.state()
    assert last["compressive_step"] == STEPS
    n = s["elements"]
    for name in ("x", "y", "r", "compactions", "stress"):
        assert last[name].shape == (n,), name
    assert last["compactions"].sum() == s["compactions"]
    assert np.array_equal(last["stress"], last["stress_yy"])
    first = run.state(FRAMES_EVERY)
    assert first["compactions"].sum() == 0
    # Loading moves the top and bottom walls in.
    assert first["walls_mm"][3] > last["walls_mm"][3]
    with pytest.raises(ValueError, match="there are: 500, 1000, 1500"):
        run.state(7)


def test_band_is_the_summarys(py_run):
    band = py_run.band
    summary = py_run.summary["band"]
    assert band["arms"] == summary["arms"] and band["limbs"] == summary["limbs"]
    assert band["onset"] == summary["central_onset"]
    assert band["limb_gamma_deg"] == summary["limbs"]["mean_gamma_deg"]
    assert band["arm_gamma_deg"] == summary["arms"]["first_48"]["arm_gamma_deg"]


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_frame_is_the_runs_frame_shape(py_run):
    png = py_run.frame_png(STEPS)
    assert png == py_run.frame_png()
    width, height = png_size(png)
    image = py_run.frame(STEPS)
    assert image.shape == (height, width, 3) and image.dtype == np.uint8
    # Discs on a background, the compacted ones in their own colour: many colours.
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 3
    small = py_run.frame(FRAMES_EVERY, color_by="stress", width=400)
    assert small.shape[1] == 400
    with pytest.raises(FileNotFoundError, match="there are: 500, 1000, 1500"):
        py_run.frame_png(7)


def test_run_refusals(py_run, tmp_path):
    scene = cbdem.Scene.load(SCENE)
    with pytest.raises(ValueError, match="--steps"):
        cbdem.run(scene, out=tmp_path / "zero", steps=0, progress=False)
    with pytest.raises(ValueError, match="loading.compressive_steps"):
        cbdem.run(scene, out=tmp_path / "long", steps=10**6, progress=False)
    # A folder holding another run's outputs is the CLI's refusal, unless force.
    with pytest.raises(FileExistsError, match="--force"):
        cbdem.run(scene.with_({"loading.compressive_steps": 5}), out=py_run.dir, progress=False)


def test_progress_callable_sees_every_step(tmp_path):
    seen = []
    # The library reports every 20 compressive steps.
    cbdem.run(cbdem.Scene.load(SCENE).with_({"loading.compressive_steps": 60}),
              out=tmp_path / "p", frames_every=0, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(20, 60), (40, 60), (60, 60)]


def test_as_frame(py_run):
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            cbdem.as_frame(py_run.stress_strain)
        return
    df = cbdem.as_frame(py_run.events)
    assert list(df.columns) == list(py_run.events)
    assert len(df) == len(py_run.events["kind"])


def test_ctrl_c_stops_the_run_with_its_outputs_and_raises(tmp_path):
    import os
    import signal

    calls = []

    def progress(done, total):
        # Ctrl-C as a terminal sends it, once, while the run holds no GIL.
        if not calls:
            os.kill(os.getpid(), signal.SIGINT)
        calls.append(done)

    out = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        cbdem.run(SCENE, out=out, steps=STEPS, progress=progress, frames_every=0)
    run = cbdem.load(out)
    assert run.summary["status"] == "interrupted"
    # Stopped within a few progress reports, not run to its end.
    assert 0 < run.summary["compressive_steps"] < STEPS
    assert run.stress_strain["compressive_step"][-1] == run.summary["compressive_steps"]
    # The next run is not stopped by the last one's Ctrl-C.
    again = cbdem.run(SCENE, out=tmp_path / "again", steps=40, progress=False, frames_every=0)
    assert again.summary["status"] == "complete"


def test_an_unstable_run_warns_and_has_no_band(tmp_path):
    # Walls 1000 × Kn stiff put dt above the stability limit: refused, or run with a warning.
    scene = cbdem.Scene.load(SCENE).with_({"walls.kw_factor": 1000, "loading.compressive_steps": 40})
    with pytest.raises(ValueError, match="stability limit"):
        cbdem.run(scene, out=tmp_path / "refused", frames_every=0, progress=False)
    with pytest.warns(RuntimeWarning, match="unstable"):
        run = cbdem.run(scene, out=tmp_path / "wild", frames_every=0, progress=False, allow_unstable=True)
    assert run.status == "unstable"
    with pytest.raises(ValueError, match="no band"):
        run.band
