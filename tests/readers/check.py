"""Reads a packing's snapshots with the real readers (OVITO's and VTK's Python packages) and
checks what they read back against the packing's own CSV files: particle count, radii,
positions, and the force-chain lines with their normal forces.

Usage: python check.py PACKING_DIR   (exit code 0 = all checks passed)
"""
import csv
import math
import sys
from pathlib import Path


def main(d: Path) -> int:
    with open(d / "particles.csv") as f:
        parts = list(csv.DictReader(f))
    with open(d / "contacts.csv") as f:
        pairs = [r for r in csv.DictReader(f) if r["kind"] == "particle"]
    n = len(parts)
    radius = [float(p["d_r"]) / 2 for p in parts]
    pos = [[float(p[k]) for k in "xyz"] for p in parts]
    force = [float(c["normal_force_n"]) for c in pairs]
    fails = []

    def check(name, ok):
        print(("ok   " if ok else "FAIL ") + name)
        if not ok:
            fails.append(name)

    # OVITO: extended XYZ.
    from ovito.io import import_file

    data = import_file(str(d / "snapshot.xyz")).compute()
    check(f"ovito: {data.particles.count} particles (expected {n})", data.particles.count == n)
    r = data.particles["Radius"]
    check("ovito: radii", max(abs(a - b) for a, b in zip(r, radius)) < 1e-9)
    p = data.particles.positions
    check("ovito: positions", max(abs(p[i][k] - pos[i][k]) for i in range(n) for k in range(3)) < 1e-9)
    cls = data.particles["class"]
    check("ovito: classes", list(cls) == [int(x["class"]) for x in parts])

    # VTK: legacy polydata, particles as vertices, force chains as lines.
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    reader = vtk.vtkPolyDataReader()
    reader.SetFileName(str(d / "snapshot.vtk"))
    reader.ReadAllScalarsOn()
    reader.Update()
    poly = reader.GetOutput()
    check(f"vtk: {poly.GetNumberOfVerts()} vertices (expected {n})", poly.GetNumberOfVerts() == n)
    check(
        f"vtk: {poly.GetNumberOfLines()} force-chain lines (expected {len(pairs)})",
        poly.GetNumberOfLines() == len(pairs),
    )
    vr = vtk_to_numpy(poly.GetPointData().GetArray("radius"))
    check("vtk: radii", max(abs(vr[i] - radius[i]) for i in range(n)) < 1e-9)
    vf = vtk_to_numpy(poly.GetCellData().GetArray("normal_force_n"))[n:]
    check(
        "vtk: line forces equal contacts.csv",
        len(vf) == len(force) and all(math.isclose(a, b, rel_tol=1e-12) for a, b in zip(vf, force)),
    )
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    check("vtk: positions", max(abs(pts[i][k] - pos[i][k]) for i in range(n) for k in range(3)) < 1e-9)
    print("all reader checks passed" if not fails else f"{len(fails)} checks failed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
