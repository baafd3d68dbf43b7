"""cbdem from Python: scenes, runs into folders, the folders read back, an engine to step.

    import cbdem
    scene = cbdem.Scene.load("scenarios/small_k2.toml").with_({"cap.k": 1})
    run = cbdem.run(scene, out="out/k1", steps=3000)
    run.stress_strain["sigma_yy_pa"]      # NumPy arrays, one per column of the CSV
    run.band["limbs"]["mean_gamma_deg"]   # the band, as summary.json holds it
    run.frame()                           # the last frame, uint8 H x W x 3

The work is done by the Rust library (the module ``cbdem._native``); this package turns
what it returns into NumPy arrays. Units are the files': SI in the CSVs, mm and MPa in the
snapshots (``state``).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from . import _native
from ._native import Scene

__all__ = ["Scene", "Run", "Engine", "run", "load", "as_frame", "__version__"]
__version__ = _native.VERSION

# Column types of stress_strain.csv and events.csv; every other column is a float.
_INTS = {
    "compressive_step",
    "compacted",
    "compactions",
    "broken_bonds",
    "time_step",
    "index",
    "compaction_number",
}
_NAMES = {"kind", "wall", "trigger", "runner"}


def _columns(d):
    """The native module's columns (lists) as NumPy arrays of the column's type."""
    out = {}
    for name, values in d.items():
        if name in _INTS:
            out[name] = np.asarray(values, dtype=np.int64)
        elif name in _NAMES:
            out[name] = np.asarray(values, dtype=str)
        else:
            out[name] = np.asarray(values, dtype=np.float64)
    return out


def _state(snap):
    """A snapshot's values, its per-element lists as arrays."""
    out = {}
    for name, value in snap.items():
        if name == "broken":
            out[name] = np.asarray(value, dtype=np.int64).reshape(-1, 2)
        elif name in ("compactions", "first_compaction", "bond_status"):
            out[name] = np.asarray(value, dtype=np.int64)
        elif name == "seed":
            out[name] = np.asarray(value, dtype=bool)
        elif isinstance(value, list):
            out[name] = np.asarray(value, dtype=np.float64)
        else:
            out[name] = value
    # The element stress the frames colour by: σyy (MPa, compression positive).
    out["stress"] = out["stress_yy"]
    return out


def _image(rgb, width, height):
    return np.frombuffer(rgb, dtype=np.uint8).reshape(height, width, 3)


def as_frame(columns):
    """Columns (``run.stress_strain``, ``run.events``, ``engine.rows()``) as a pandas DataFrame."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError(
            "as_frame needs pandas (pip install pandas); the columns themselves are NumPy arrays"
        ) from e
    return pandas.DataFrame(columns)


class Run:
    """A run folder, read through cbdem's own readers. Nothing is cached: a folder that a run
    is still writing reads as it is now."""

    def __init__(self, dir):
        self.dir = Path(dir)
        if not self.dir.is_dir():
            raise FileNotFoundError(f"{self.dir}: no such run folder")

    def __repr__(self):
        return f"Run({str(self.dir)!r}, status={self.status!r})"

    @property
    def stress_strain(self):
        """stress_strain.csv: one array per column (every ``output.every`` steps, and the last)."""
        return _columns(_native.read_stress_strain(self.dir))

    @property
    def events(self):
        """events.csv: one array per column (names "" and numbers NaN where the file is empty)."""
        return _columns(_native.read_events(self.dir))

    @property
    def summary(self):
        """summary.json as a dict."""
        return _native.read_summary(self.dir)

    @property
    def status(self):
        return self.summary.get("status")

    @property
    def band(self):
        """The band of the final state: summary.json's ``band`` (arms, limbs, central_onset, …),
        or measured again from the folder's files where the summary holds none, with
        ``onset`` (the central onset), ``arm_gamma_deg`` and ``limb_gamma_deg`` at the top."""
        summary = self.summary
        if summary.get("status") == "unstable":
            # Its dt is above the stability limit (allow_unstable): the final state is not a band,
            # and cbdem run does not analyse it either.
            raise ValueError(f"{self.dir}: an unstable run (dt above the stability limit) has no band to analyse")
        band = summary.get("band") or _native.analyze_band(self.dir)
        return _band(band)

    @property
    def steps(self):
        """The compressive steps the folder holds snapshots (and so states and frames) of."""
        return _native.snapshot_steps(self.dir)

    def state(self, step=None):
        """The state at a snapshot (None: the last): x, y, r (mm), compactions, stress (σyy,
        MPa), seed, broken (element pairs), ux, uy, vx, vy, and the moment's walls_mm and σyy."""
        return _state(_native.read_snapshot(self.dir, step))

    def frame(self, step=None, color_by=None, width=None, renderer="cpu"):
        """The frame of a snapshot (None: the last) as a uint8 array H x W x 3, drawn again in
        the run's frame style (its colouring, its width) unless told otherwise."""
        return _image(*_native.render_frame(self.dir, step, color_by, width, renderer))

    def frame_png(self, step=None, color_by="state"):
        """The path of the frame PNG the run wrote at ``step`` (None: the last it wrote)."""
        folder = self.dir / {"state": "frames", "stress": "frames_stress", "order": "frames_order"}[color_by]
        pngs = sorted(folder.glob("*.png")) if folder.is_dir() else []
        if step is None:
            if not pngs:
                raise FileNotFoundError(f"{folder}: the run wrote no frames (frames_every = 0?)")
            return pngs[-1]
        path = folder / f"{int(step):06d}.png"
        if not path.is_file():
            have = ", ".join(str(int(p.stem)) for p in pngs) or "none"
            raise FileNotFoundError(f"{path}: no frame of compressive step {step}; there are: {have}")
        return path


def _band(band):
    band = dict(band)
    band["onset"] = band.get("central_onset")
    band["arm_gamma_deg"] = band["arms"]["first_48"].get("arm_gamma_deg")
    band["limb_gamma_deg"] = band["limbs"].get("mean_gamma_deg")
    return band


def run(
    scene,
    out=None,
    backend="cpu",
    precision=None,
    steps=None,
    progress=True,
    frames_every=None,
    **options,
):
    """Runs a scene (a ``Scene`` or a scene file's path) into its folder as ``cbdem run``
    does, with the same defaults and so the same files, and returns the ``Run``.

    ``out`` defaults to ``out/<scene name>``; ``precision`` None is f64 on the CPU (f32 on the
    GPU); ``progress`` is a bool or a callable ``(done, total)``. Further options, as the
    command line's flags: ``threads``, ``force``, ``renderer``, ``checkpoint_every``, ``vtk``,
    ``allow_unstable``. The GIL is released while it runs; Ctrl-C stops it at the end of a
    compressive step (seen every 20), with every output written and the folder
    ``interrupted`` (resumable with ``cbdem run --resume``), then raises KeyboardInterrupt.
    """
    if not isinstance(scene, Scene):
        scene = os.fspath(scene)
    dir, status, stopped = _native.run(
        scene,
        out=None if out is None else os.fspath(out),
        backend=backend,
        precision=precision,
        steps=steps,
        progress=progress,
        frames_every=frames_every,
        **options,
    )
    if stopped is not None:
        warnings.warn(f"{dir}: the run stopped early ({status}): {stopped}", RuntimeWarning, stacklevel=2)
    elif status == "unstable":
        warnings.warn(
            f"{dir}: the run is unstable: its dt is above the stability limit (allow_unstable), so its"
            " results are not physics and its band is not analysed",
            RuntimeWarning,
            stacklevel=2,
        )
    return Run(dir)


def load(dir):
    """The run folder ``dir``."""
    return Run(dir)


class Engine:
    """A scene's loading, advanced a chunk of compressive steps at a time on the same driver
    as ``run``: chunks of any sizes give the whole run's rows and events bit for bit.

        e = cbdem.Engine(cbdem.Scene.load("scenarios/small_k2.toml"))
        e.advance(1000)
        e.rows()["sigma_yy_pa"][-1], e.state()["compactions"].sum()
    """

    def __init__(self, scene, backend="cpu", precision=None, threads=0):
        if not isinstance(scene, Scene):
            scene = Scene.load(os.fspath(scene))
        self._e = _native.Engine(scene, backend, precision, threads)

    def __repr__(self):
        return repr(self._e)

    def advance(self, n):
        """Runs the next ``n`` compressive steps; returns the compressive steps done in all."""
        return self._e.advance(int(n))

    @property
    def step(self):
        """Compressive steps done."""
        return self._e.step

    @property
    def scene(self):
        return self._e.scene

    @property
    def backend(self):
        return self._e.backend

    @property
    def stopped(self):
        """Why a guard stopped the loading, or None."""
        return self._e.stopped

    def rows(self):
        """One row per compressive step done (stress_strain.csv's columns, full precision)."""
        return _columns(self._e.rows())

    def events(self):
        """Every event so far (events.csv's columns, full precision)."""
        return _columns(self._e.events())

    def state(self):
        """The state now, as ``Run.state`` gives a snapshot's."""
        return _state(self._e.state())

    def band(self):
        """The band measured on the state now, as ``Run.band``."""
        return _band(self._e.band())

    def frame(self, color_by=None, width=None, renderer="cpu"):
        """The state now drawn as a frame: uint8 H x W x 3."""
        return _image(*self._e.frame(color_by, width, renderer))

    def csv_files(self):
        """What a run folder of this loading would hold in stress_strain.csv, events.csv and
        tip.csv, by file name (the folder's own writers)."""
        return dict(self._e.csv_files())
