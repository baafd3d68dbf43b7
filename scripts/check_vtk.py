#!/usr/bin/env python3
"""Checks a run folder's VTK series (vtu/, run.pvd) against its snapshots, with Python's
standard library alone: a reader of the VTK XML UnstructuredGrids cbdem writes (raw
appended data, UInt64 headers, zlib or not), written from the file format's description.
Where VTK's Python modules are installed (`pip install vtk`), VTK's own reader loads every
file as well.

Every timestep of run.pvd has its three blocks (part 0 elements, 1 bonds, 2 walls); each
file has its fields with their components; the elements are the snapshot's, point k being
element k (`id`), with `row` and `column` the lattice's layout; the values are the
snapshot's in SI units (m, m/s, N, Pa), compared at float32 precision (relative 1e-6: the
files hold float32, the snapshots its shortest decimal in mm and MPa); `first_compaction`
is -1 for an element never compacted. Prints what it read; exits 1 naming the first
difference. Usage: check_vtk.py OUT_DIR"""

import json
import math
import struct
import sys
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

# Name: (components, type) of the fields of each block.
POINT = {"id": (1, "Int32"), "row": (1, "Int32"), "column": (1, "Int32"),
         "radius_m": (1, "Float32"), "displacement_m": (3, "Float32"),
         "velocity_m_per_s": (3, "Float32"), "compactions": (1, "Int32"),
         "seed": (1, "UInt8"), "first_compaction": (1, "Int64"),
         "sigma_xx_Pa": (1, "Float32"), "sigma_yy_Pa": (1, "Float32"),
         "sigma_xy_Pa": (1, "Float32")}
BOND = {"id": (1, "Int32"), "status": (1, "UInt8"), "Fn_N": (1, "Float32"),
        "Fs_N": (1, "Float32")}
WALL = {"wall": (1, "Int32"), "position_m": (1, "Float32"),
        "displacement_m": (1, "Float32")}
PARTS = {"0": ("elements", POINT), "1": ("bonds", BOND), "2": ("walls", WALL)}
NEVER, UNKNOWN = -1, -2
# Float32's relative rounding step is 1.2e-7; a value converted once to SI and rounded once
# to float32 is at most half a step from the snapshot's, converted the same way.
REL = 1e-6
TYPES = {"Float32": "f", "Float64": "d", "Int32": "i", "Int64": "q", "UInt8": "B",
         "UInt64": "Q"}
WORST = [0.0, ""]


def fail(msg):
    raise SystemExit(msg)


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def u64(b, at):
    return struct.unpack_from("<Q", b, at)[0]


def cut(block, offset, compressed):
    """The bytes of the array at `offset` of the appended block."""
    if not compressed:
        n = u64(block, offset)
        return block[offset + 8:offset + 8 + n]
    nb, nu, last = u64(block, offset), u64(block, offset + 8), u64(block, offset + 16)
    sizes = [u64(block, offset + 24 + 8 * k) for k in range(nb)]
    at, out = offset + 24 + 8 * nb, b""
    for k, nc in enumerate(sizes):
        part = zlib.decompress(block[at:at + nc])
        if len(part) != (last if k + 1 == nb and last else nu):
            fail(f"zlib block {k} of the array at {offset}: {len(part)} bytes")
        out += part
        at += nc
    return out


def read(path):
    """A .vtu file as a dict: counts, points, point and cell arrays, cells."""
    data = path.read_bytes()
    tag = b'<AppendedData encoding="raw">'
    at = data.find(tag)
    if at < 0:
        fail(f"{path}: no raw appended data")
    root = ET.fromstring(data[:at].decode() + "</VTKFile>")
    for k, v in [("type", "UnstructuredGrid"), ("byte_order", "LittleEndian"),
                 ("header_type", "UInt64")]:
        if root.get(k) != v:
            fail(f"{path}: {k} {root.get(k)}, not {v}")
    compressor = root.get("compressor")
    if compressor not in (None, "vtkZLibDataCompressor"):
        fail(f"{path}: compressor {compressor}")
    block = data[data.index(b"_", at + len(tag)) + 1:]
    piece = root.find("UnstructuredGrid/Piece")
    g = {"points": int(piece.get("NumberOfPoints")), "cells": int(piece.get("NumberOfCells"))}

    def arrays(section):
        out = {}
        for d in piece.findall(f"{section}/DataArray"):
            fmt = TYPES[d.get("type")]
            raw = cut(block, int(d.get("offset")), compressor is not None)
            n = len(raw) // struct.calcsize(fmt)
            out[d.get("Name")] = (int(d.get("NumberOfComponents", "1")), d.get("type"),
                                  list(struct.unpack(f"<{n}{fmt}", raw)))
        return out

    g["point_data"], g["cell_data"] = arrays("PointData"), arrays("CellData")
    g["xyz"] = arrays("Points")["Points"][2]
    cells = arrays("Cells")
    g["connectivity"], g["offsets"], g["types"] = (
        cells[k][2] for k in ("connectivity", "offsets", "types"))
    if len(g["xyz"]) != 3 * g["points"] or len(g["offsets"]) != g["cells"]:
        fail(f"{path}: the points or cells do not match their counts")
    return g


def fields(data, want, tuples, path):
    """The values of each field of `want`, checked for its components, type and size."""
    for name, (comps, ty) in want.items():
        got = data.get(name)
        if got is None or got[:2] != (comps, ty):
            fail(f"{path}: field {name} missing or not {comps} × {ty}: {got and got[:2]}")
        if len(got[2]) != comps * tuples:
            fail(f"{path}: {len(got[2])} values of {name} for {tuples} tuples")
    return {n: v[2] for n, v in data.items()}


def close(got, want, what, path):
    """Equal at float32 precision (relative REL), NaN equal to NaN."""
    if len(got) != len(want):
        fail(f"{path}: {len(got)} values of {what}, the snapshot {len(want)}")
    for k, (a, b) in enumerate(zip(got, want)):
        if math.isnan(a) or math.isnan(b):
            if not (math.isnan(a) and math.isnan(b)):
                fail(f"{path}: {what}[{k}] = {a}, the snapshot {b}")
            continue
        d = abs(a - b)
        scale = max(abs(a), abs(b))
        if d > REL * scale:
            fail(f"{path}: {what}[{k}] = {a!r} differs from the snapshot's {b!r}")
        if scale > 0 and d / scale > WORST[0]:
            WORST[:] = [d / scale, what]


def si(values, scale):
    """The snapshot's float32 values (mm, MPa) as the file writes them: float64, scaled,
    rounded once to float32."""
    return [f32(f32(v) * scale) for v in values]


def nan_unless(snap, key, n):
    v = snap.get(key) or []
    return v if v else [math.nan] * n


def check_layout(row, col, path):
    """Elements are numbered row by row from the bottom left: row r's columns 0, 1, …,
    even rows one element longer than odd rows."""
    lengths = []
    for k, (r, c) in enumerate(zip(row, col)):
        if c == 0 and r == len(lengths):
            lengths.append(0)
        if r != len(lengths) - 1 or c != lengths[-1]:
            fail(f"{path}: element {k} at row {r}, column {c} breaks the row-by-row order")
        lengths[-1] += 1
    for r, n in enumerate(lengths):
        if n != lengths[0] - r % 2:
            fail(f"{path}: row {r} holds {n} elements, row 0 {lengths[0]}")
    return len(lengths), lengths[0] if lengths else 0


def check_elements(g, snap, path, step0):
    n = g["points"]
    p = fields(g["point_data"], POINT, n, path)
    if g["cells"] != n or g["connectivity"] != list(range(n)) or set(g["types"]) - {1}:
        fail(f"{path}: not one vertex cell per point, in point order")
    if p["id"] != list(range(n)):
        fail(f"{path}: id is not the point index")
    layout = check_layout(p["row"], p["column"], path)
    x, y = g["xyz"][0::3], g["xyz"][1::3]
    if step0:
        # The initial lattice: x grows along a row, rows climb.
        for k in range(1, n):
            same_row = p["row"][k] == p["row"][k - 1]
            if (same_row and not x[k] > x[k - 1]) or (not same_row and not y[k] > y[k - 1]):
                fail(f"{path}: element {k} is not where row {p['row'][k]}, column "
                     f"{p['column'][k]} is at the start")
    if snap is None:
        return layout
    if n != len(snap["x"]):
        fail(f"{path}: {n} points for {len(snap['x'])} elements")
    close(x, si(snap["x"], 1e-3), "x (m)", path)
    close(y, si(snap["y"], 1e-3), "y (m)", path)
    close(g["xyz"][2::3], [0.0] * n, "z", path)
    close(p["radius_m"], si(snap["r"], 1e-3), "radius_m", path)
    for f, (a, b), s in [("displacement_m", ("ux", "uy"), 1e-3),
                         ("velocity_m_per_s", ("vx", "vy"), 1e-3)]:
        if snap.get(a):
            close(p[f][0::3], si(snap[a], s), f + " x", path)
            close(p[f][1::3], si(snap[b], s), f + " y", path)
    for f, key in [("sigma_xx_Pa", "stress_xx"), ("sigma_yy_Pa", "stress_yy"),
                   ("sigma_xy_Pa", "stress_xy")]:
        close(p[f], si(nan_unless(snap, key, n), 1e6), f, path)
    if p["compactions"] != snap["compactions"]:
        fail(f"{path}: compactions differ from the snapshot")
    if [bool(s) for s in p["seed"]] != snap["seed"]:
        fail(f"{path}: seed differs from the snapshot")
    first = snap.get("first_compaction") or []
    for k, (f, c) in enumerate(zip(p["first_compaction"], snap["compactions"])):
        if first:
            ok = f == (first[k] or NEVER)
        else:
            # A snapshot without first compactions: `cbdem render --vtk` takes them from
            # events.csv where there is one, else says UNKNOWN.
            ok = f == NEVER if c == 0 else f == UNKNOWN or 0 < f <= snap["compressive_step"]
        if not ok or (c == 0) != (f == NEVER):
            fail(f"{path}: first_compaction[{k}] = {f} for {c} compactions "
                 f"(the snapshot: {first[k] if first else 'none'})")
    return layout


def check_bonds(g, snap, path, n):
    nb = g["cells"]
    c = fields(g["cell_data"], BOND, nb, path)
    if g["points"] != n or set(g["types"]) - {3} or g["offsets"] != list(range(2, 2 * nb + 1, 2)):
        fail(f"{path}: not {n} points and line cells")
    if c["id"] != list(range(nb)):
        fail(f"{path}: id is not the cell index")
    if snap is None:
        return
    pairs = list(zip(g["connectivity"][0::2], g["connectivity"][1::2]))
    broken = {tuple(b) for b in snap["broken"]}
    if {pairs[k] for k in range(nb) if c["status"][k] != 0} != broken:
        fail(f"{path}: the bonds not intact are not the snapshot's broken pairs")
    if snap.get("bond_status"):
        if c["status"] != snap["bond_status"]:
            fail(f"{path}: status differs from the snapshot")
    close(c["Fn_N"], si(nan_unless(snap, "bond_fn", nb), 1.0), "Fn_N", path)
    close(c["Fs_N"], si(nan_unless(snap, "bond_fs", nb), 1.0), "Fs_N", path)


def check_walls(g, snap, path):
    c = fields(g["cell_data"], WALL, g["cells"], path)
    walls = c["wall"]
    if g["points"] != 4 or set(g["types"]) - {3} or not {2, 3} <= set(walls) <= {0, 1, 2, 3} \
            or len(set(walls)) != len(walls):
        fail(f"{path}: not the walls as lines (walls {walls})")
    x, y = g["xyz"][0::3], g["xyz"][1::3]
    for k, w in enumerate(walls):
        ends = g["connectivity"][2 * k:2 * k + 2]
        on = [x[e] if w < 2 else y[e] for e in ends]
        close(on, [c["position_m"][k]] * 2, f"the ends of wall {w}", path)
    if snap is None:
        return
    pos = [snap["walls_mm"][w] * 1e-3 for w in walls]
    start = [[0.0, snap["extent_mm"][0], 0.0, snap["extent_mm"][1]][w] * 1e-3 for w in walls]
    close(c["position_m"], [f32(v) for v in pos], "position_m", path)
    inward = [f32((p - s) * (1 if w % 2 == 0 else -1)) for p, s, w in zip(pos, start, walls)]
    close(c["displacement_m"], inward, "displacement_m", path)


def vtk_reader():
    try:
        from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
        import vtkmodules
    except ImportError:
        return None, None

    def load(path):
        r = vtkXMLUnstructuredGridReader()
        r.SetFileName(str(path))
        r.Update()
        if r.GetErrorCode() != 0:
            fail(f"{path}: VTK error {r.GetErrorCode()}")
        o = r.GetOutput()
        return o.GetNumberOfPoints(), o.GetNumberOfCells()
    return load, vtkmodules.__version__


def main(out):
    out = Path(out)
    load, version = vtk_reader()
    steps = {}
    for d in ET.parse(out / "run.pvd").getroot().iter("DataSet"):
        step, part = int(d.get("timestep")), d.get("part")
        if steps and step < max(steps):
            fail(f"run.pvd: timestep {step} after {max(steps)}")
        if part not in PARTS or d.get("name") != PARTS[part][0]:
            fail(f"run.pvd: timestep {step}: part {part} named {d.get('name')}")
        if part in steps.setdefault(step, {}):
            fail(f"run.pvd: timestep {step} lists part {part} twice")
        steps[step][part] = d
    for step, parts in steps.items():
        if sorted(parts) != sorted(PARTS):
            fail(f"run.pvd: timestep {step} has parts {sorted(parts)}, not elements, bonds "
                 "and walls")
        snap_path = out / "snapshots" / f"{step:06}.json"
        snap = json.loads(snap_path.read_text()) if snap_path.exists() else None
        if snap:
            for attr, key in [("eps_yy", "eps_yy"), ("sigma_yy_Pa", "sigma_yy")]:
                got, want = float(parts["0"].get(attr)), snap[key]
                if abs(got - want) > 1e-8 * abs(want):
                    fail(f"run.pvd: timestep {step}: {attr} {got}, the snapshot {want}")
        g = {k: read(out / d.get("file")) for k, d in parts.items()}
        rows, columns = check_elements(g["0"], snap, out / parts["0"].get("file"), step == 0)
        check_bonds(g["1"], snap, out / parts["1"].get("file"), g["0"]["points"])
        check_walls(g["2"], snap, out / parts["2"].get("file"))
        if load:
            for k, d in parts.items():
                if load(out / d.get("file")) != (g[k]["points"], g[k]["cells"]):
                    fail(f"{d.get('file')}: VTK reads other counts")
        print(f"step {step}: {g['0']['points']} elements ({rows} rows of {columns} and "
              f"{columns - 1}), {g['1']['cells']} bonds, {g['2']['cells']} walls"
              + ("" if snap else " (no snapshot to compare)"))
    if not steps:
        fail("run.pvd lists no frames")
    print(f"{len(steps)} frames{', step 0 among them' if 0 in steps else ''}; largest relative "
          f"difference from the snapshots {WORST[0]:.3g} ({WORST[1] or 'none'}); "
          + (f"VTK {version} read every file" if load else "VTK not installed: its reader not tried"))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out")
