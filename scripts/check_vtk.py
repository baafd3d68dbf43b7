#!/usr/bin/env python3
"""Reads a run folder's VTK series with VTK itself (`pip install vtk`): every file run.pvd
lists loads with vtkXMLUnstructuredGridReader, with one point per element of the snapshot
of its step, one line cell per bond, every field with its components, and the snapshot's
values (radius, displacement, compactions, seed, σyy). Usage: check_vtk.py OUT_DIR"""

import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

POINT = {"radius": 1, "displacement": 3, "velocity": 3, "compactions": 1, "seed": 1,
         "first_compaction": 1, "sigma_yy": 1, "sigma_xx": 1}
CELL = {"status": 1, "Fn": 1, "Fs": 1}


def read(path):
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    if r.GetErrorCode() != 0:
        raise SystemExit(f"{path}: VTK error {r.GetErrorCode()}")
    return r.GetOutput()


def arrays(data, want, path):
    got = {data.GetArrayName(k): data.GetArray(k) for k in range(data.GetNumberOfArrays())}
    for name, comps in want.items():
        a = got.get(name)
        if a is None or a.GetNumberOfComponents() != comps:
            raise SystemExit(f"{path}: field {name} missing or not of {comps} components")
    return {n: vtk_to_numpy(a) for n, a in got.items()}


def main(out):
    out = Path(out)
    sets = ET.parse(out / "run.pvd").getroot().iter("DataSet")
    last, frames = -1, 0
    for d in sets:
        step, path = int(d.get("timestep")), out / d.get("file")
        if step < last:
            raise SystemExit(f"run.pvd: timestep {step} after {last}")
        last = step
        g = read(path)
        snap_path = out / "snapshots" / f"{step:06}.json"
        snap = json.loads(snap_path.read_text()) if snap_path.exists() else None
        n = g.GetNumberOfPoints()
        if snap and n != len(snap["x"]):
            raise SystemExit(f"{path}: {n} points for {len(snap['x'])} elements")
        if d.get("part") == "0":
            frames += 1
            p = arrays(g.GetPointData(), POINT, path)
            if g.GetNumberOfCells() != n:
                raise SystemExit(f"{path}: {g.GetNumberOfCells()} cells for {n} points")
            if snap:
                def close(a, b, what):
                    if len(a) != len(b) or any(not (x == y or (math.isnan(x) and math.isnan(y)))
                                               for x, y in zip(a, b)):
                        raise SystemExit(f"{path}: {what} differs from the snapshot")
                close(list(map(float, p["radius"])), [float(x) for x in snap["r"]], "radius")
                close([int(x) for x in p["compactions"]], snap["compactions"], "compactions")
                close([bool(x) for x in p["seed"]], snap["seed"], "seed")
                close(list(map(float, p["sigma_yy"])), snap["stress_yy"], "sigma_yy")
                if snap.get("ux"):
                    close([float(x) for x in p["displacement"][:, 0]], snap["ux"], "displacement")
        else:
            c = arrays(g.GetCellData(), CELL, path)
            if snap and snap.get("bond_status"):
                if [int(x) for x in c["status"]] != snap["bond_status"]:
                    raise SystemExit(f"{path}: status differs from the snapshot")
        print(f"{path.relative_to(out)}: {n} points, {g.GetNumberOfCells()} cells")
    print(f"{frames} frames read by VTK {__import__('vtkmodules').__version__}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out")
