#!/usr/bin/env python3
"""Writes scenarios/chevron/: the readings issue 31's decisions point at, as scene files named
<combination>_k<k>.toml (and <combination>_s25_k2 / _s100_k2 for the settling check), so that
`cbdem sweep scenarios/chevron/... --replicas 3` and `cbdem readings` take them as they take the
earlier searches. Re-run after changing a combination; the files are committed."""
import os

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenarios", "chevron")
KS = ["0.5", "0.75", "1", "1.5", "2", "3", "inf"]

# combination -> (why, extra TOML sections)
COMBOS = {
    "gravity": (
        "the default reading with gravity as the paper's force sum states it (§2.1), 9.81 m/s² in −y",
        {"loading": ["gravity = 9.81"], "readings": []},
    ),
    "every_step_gravity": (
        "cap checked every time step, with gravity (9.81 m/s² in −y)",
        {"loading": ["gravity = 9.81"], "readings": ['cap_check = "every_step"']},
    ),
    "ks2e6_every_step": (
        "cap checked every time step, Ks = 2.0e6 N/m (between the published 1.34e6 and tested-ν 2.82e6)",
        {"loading": [], "readings": ['cap_check = "every_step"'], "interelement": ["Ks = 2.0e6"]},
    ),
    "ks2e6_every_step_gravity": (
        "cap checked every time step, Ks = 2.0e6 N/m, with gravity",
        {"loading": ["gravity = 9.81"], "readings": ['cap_check = "every_step"'], "interelement": ["Ks = 2.0e6"]},
    ),
    "ks282_every_step": (
        "cap checked every time step, Ks from the tested ν = 0.19 (2.82e6 N/m)",
        {"loading": [], "readings": ['cap_check = "every_step"', 'ks = "tested_nu"']},
    ),
    "ks2e6": (
        "the default check, Ks = 2.0e6 N/m",
        {"loading": [], "readings": [], "interelement": ["Ks = 2.0e6"]},
    ),
}


def scene(combo, k, substeps=50):
    why, extra = COMBOS[combo]
    name = f"{combo}_k{k}" if substeps == 50 else f"{combo}_s{substeps}_k{k}"
    lines = [
        f"# Issue 31 (the chevron, from the decisions): {why}; k = {k}, small model.",
        "# Written by scripts/chevron_scenes.py.",
        f'name = "{name}"',
        f'description = "small model, k = {k}, reading {combo}"',
        "",
        "[cap]",
        f"k = {k}",
        "",
        "[lattice]",
        "rows = 13",
        "columns = 48",
        "",
        "[seeds]",
        'shape = "diamond"',
        "",
    ]
    if substeps != 50:
        # The settling check (scenarios/settling): the wall step per compressive step fixed,
        # the time steps the model settles in between changed.
        lines += ["[walls]", "step_y = 2.040000e-09", "step_x = 6.130000e-10", ""]
    if extra.get("interelement"):
        lines += ["[interelement]"] + extra["interelement"] + [""]
    lines += ["[loading]", "compressive_steps = 18000", f"substeps = {substeps}"]
    lines += extra["loading"] + ["", "[output]", "frames_every = 18000"]
    lines += (["every = 10"] if substeps != 50 else []) + [""]
    lines += ["[readings]"] + extra["readings"]
    with open(os.path.join(HERE, name + ".toml"), "w") as f:
        f.write("\n".join(lines) + "\n")


for combo in COMBOS:
    for k in KS:
        scene(combo, k)
    for substeps in (25, 100):
        scene(combo, "2", substeps)
