"""Reads a packing's snapshots with the real readers (OVITO's and VTK's Python packages) and
checks what they read back against the packing's own CSV files: particle count, radii,
positions, and the force-chain lines with their normal forces; reads the LAMMPS dump with
OVITO the same way, reads packing.npz with numpy, and recomputes Φ(z) and g(r) with numpy
from particles.csv.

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
    # OVITO: the LAMMPS dump (SI units, ids from 1, type = class + 1).
    header = open(d / "snapshot.xyz").readlines()[1]
    d_min = float(header.split("d_min_m=")[1].split()[0])
    dump = import_file(str(d / "snapshot.dump")).compute()
    check(f"ovito dump: {dump.particles.count} particles", dump.particles.count == n)
    ids = list(dump.particles["Particle Identifier"])
    order = sorted(range(n), key=lambda k: ids[k])
    check("ovito dump: ids 1..n", [ids[k] for k in order] == list(range(1, n + 1)))
    dp = dump.particles.positions
    check(
        "ovito dump: positions (m)",
        max(abs(dp[order[i]][k] / d_min - pos[i][k]) for i in range(n) for k in range(3)) < 1e-9,
    )
    dr = dump.particles["Radius"]
    # OVITO keeps radii in single precision.
    check("ovito dump: radii (m)", max(abs(dr[order[i]] / d_min / radius[i] - 1) for i in range(n)) < 2e-7)
    dt = dump.particles["Particle Type"]
    check("ovito dump: types", all(dt[order[i]] == int(parts[i]["class"]) + 1 for i in range(n)))
    dc = dump.particles["contacts"]
    check("ovito dump: contacts", all(int(dc[order[i]]) == int(parts[i]["contacts"]) for i in range(n)))

    # Φ(z) and g(r), recomputed here with numpy from particles.csv and the snapshot's box.
    import numpy as np

    lattice = [float(v) for v in header.split('Lattice="')[1].split('"')[0].split()]
    lx, ly, height = lattice[0], lattice[4], lattice[8]
    z = np.array([p[2] for p in pos])
    rad = np.array(radius)
    with open(d / "phi_profile.csv") as f:
        prof = list(csv.DictReader(f))
    lo = np.array([float(r["z_lo"]) for r in prof])
    hi = np.array([float(r["z_hi"]) for r in prof])
    u1 = np.maximum(lo[:, None] - z[None, :], -rad[None, :])
    u2 = np.minimum(hi[:, None] - z[None, :], rad[None, :])
    cap = np.where(u2 > u1, np.pi * (rad**2 * (u2 - u1) - (u2**3 - u1**3) / 3), 0.0)
    phi = cap.sum(axis=1) / (lx * ly * (hi - lo))
    got = np.array([float(r["phi"]) for r in prof])
    check(f"phi(z): {len(prof)} slabs against numpy", np.abs(phi - got).max() < 2e-6)
    check("phi(z): slabs cover the cell", abs(lo[0]) < 1e-9 and abs(hi[-1] - height) < 1e-5)

    with open(d / "result.csv") as f:
        res = next(csv.DictReader(f))
    w_lo, w_hi = float(res["bulk_lo"]), float(res["bulk_hi"])
    with open(d / "rdf.csv") as f:
        rdf = list(csv.DictReader(f))
    r_lo = np.array([float(r["r_lo"]) for r in rdf])
    r_hi = np.array([float(r["r_hi"]) for r in rdf])
    g_got = np.array([float(r["g"]) for r in rdf])
    bin_w = r_hi[0] - r_lo[0]
    xyz = np.array(pos)
    box = np.array([lx, ly])

    def counts_of(inside):
        counts = np.zeros(len(rdf), dtype=np.int64)
        for i in np.flatnonzero(inside):
            dd = xyz - xyz[i]
            dd[:, :2] -= box * np.round(dd[:, :2] / box)
            r = np.sqrt((dd**2).sum(axis=1))
            k = np.floor(r / bin_w)
            k = k[(np.arange(n) != i) & (k < len(rdf))].astype(int)
            np.add.at(counts, k, 1)
        return counts

    # result.csv rounds the window to 1e-4: a centre that close to its edges may be on
    # either side, so each such choice is tried. g(r) is turned back into pair counts per
    # shell (integers, up to the window's rounding in the density) and compared exactly,
    # but for a pair a rounding away from a shell edge (particles.csv has 12 decimals),
    # which may sit in the next shell: at most two such moves.
    near = np.flatnonzero((np.abs(z - w_lo) < 2e-4) | (np.abs(z - w_hi) < 2e-4))
    sure = (z > w_lo) & (z < w_hi)
    sure[near] = False
    matched = False
    for mask in range(2 ** min(len(near), 4)):
        inside = sure.copy()
        for b, i in enumerate(near[:4]):
            inside[i] = bool(mask >> b & 1)
        density = inside.sum() / (lx * ly * (w_hi - w_lo))
        ideal = density * 4 / 3 * np.pi * (r_hi**3 - r_lo**3)
        got = g_got * ideal * inside.sum()
        if np.abs(got - np.round(got)).max() > 0.05:
            continue
        diff = np.round(got).astype(np.int64) - counts_of(inside)
        if diff.sum() == 0 and np.abs(diff).sum() <= 4 and np.abs(diff).max() <= 1:
            matched = True
            break
    check(f"g(r): {len(rdf)} shells against numpy (window {w_lo}..{w_hi})", matched)
    check("g(r): the contact peak is near r = d", g_got[r_lo < 0.9].max() < 1e-9 and g_got.max() > 1)

    # packing.npz with numpy: the same particles and contacts as the CSV files, in SI units.
    with np.load(d / "packing.npz") as npz:
        check("npz: units said", "metres" in str(npz["units"]) or " m," in str(npz["units"]))
        check("npz: d_min", abs(float(npz["d_min"]) - d_min) <= 1e-15 * d_min)
        check("npz: positions", npz["positions"].shape == (n, 3) and np.abs(npz["positions"] / d_min - xyz).max() < 1e-9)
        check("npz: radii", np.abs(npz["radii"] / d_min - rad).max() < 1e-12)
        check("npz: classes", list(npz["class"]) == [int(x["class"]) for x in parts])
        check("npz: contact numbers", list(npz["contact_number"]) == [int(x["contacts"]) for x in parts])
        check("npz: box", np.allclose(npz["box"] / d_min, [lx, ly, height], rtol=1e-12))
        check("npz: periodic x, y", list(npz["periodic"]) == [True, True, False])
        check("npz: state hash", str(npz["state_hash"]) == res["state_hash"])
        with open(d / "contacts.csv") as f:
            every = list(csv.DictReader(f))
        pairs = npz["pairs"]
        check(
            f"npz: {len(pairs)} contacts as contacts.csv",
            pairs.shape == (len(every), 2)
            and all(int(r["i"]) == a and int(r["j"]) == b for r, (a, b) in zip(every, pairs)),
        )
        check(
            "npz: normal forces (N)",
            np.allclose(npz["normal_force"], [float(r["normal_force_n"]) for r in every], rtol=1e-12, atol=0),
        )

    print("all reader checks passed" if not fails else f"{len(fails)} checks failed")
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1])))
