#!/usr/bin/env python3
"""The validation table of a protocol against another: per α, each quantity's mean ± sd over
seeds under both, their difference, and that difference in pooled seed standard deviations
(sqrt((sd_a^2 + sd_b^2) / 2)); |diff| <= 2 pooled sd is agreement.

Usage: scripts/compare-protocols.py OLD_SWEEP NEW_SWEEP [OLD_NAME NEW_NAME]
A side may be several sweep directories joined by commas (their packings pooled).
Each sweep directory holds the packings of one method (`alpha-<a>-seed-<s>/result.csv`,
`connectivity.csv` for P_c among c >= 4 and `connectivity_by_size.csv` for P_dc(1, 4)).
Prints a Markdown table."""
import csv, math, pathlib, statistics, sys

QUANTITIES = [
    ("phi", "Φ"),
    ("phi_bulk", "Φ bulk"),
    ("z_mech", "Z_mech"),
    ("z_mech_bulk", "Z_mech bulk"),
    ("rattler_fraction", "rattlers"),
    ("floating_fraction", "floaters"),
    ("p_c3", "P_c(3)"),
    ("p_c4", "P_c(4)"),
    ("p_c5", "P_c(5)"),
    ("p_c6", "P_c(6)"),
    ("p_c7", "P_c(7)"),
    ("p_c4_of_c_ge_4", "P_c(4) of c ≥ 4"),
    ("p_c5_of_c_ge_4", "P_c(5) of c ≥ 4"),
    ("p_c6_of_c_ge_4", "P_c(6) of c ≥ 4"),
    ("p_c7_of_c_ge_4", "P_c(7) of c ≥ 4"),
    ("p_dc_smallest_c4", "P_dc(1, 4)"),
    ("wall_force_ratio", "wall/load"),
    ("max_overlap_ratio", "δmax/dmax"),
    ("steps", "steps"),
    ("wall_time_s", "wall s"),
]


def packings(sweep):
    """Per α, one dict of quantities per seed."""
    out = {}
    dirs = [d for part in sweep.split(",") for d in pathlib.Path(part).glob("alpha-*")]
    for d in sorted(dirs):
        result = d / "result.csv"
        if not result.exists():
            continue
        row = next(csv.DictReader(open(result)))
        q = {k: float(v) for k, v in row.items() if k not in ("state_hash",)}
        conn = list(csv.DictReader(open(d / "connectivity.csv")))
        ge4 = sum(float(r["fraction"]) for r in conn if int(r["c"]) >= 4)
        for c in range(4, 8):
            f = sum(float(r["fraction"]) for r in conn if int(r["c"]) == c)
            q[f"p_c{c}_of_c_ge_4"] = f / ge4 if ge4 > 0 else float("nan")
        by_size = list(csv.DictReader(open(d / "connectivity_by_size.csv")))
        q["p_dc_smallest_c4"] = sum(
            float(r["fraction"]) for r in by_size if int(r["class"]) == 0 and int(r["c"]) == 4
        )
        out.setdefault(q["alpha"], []).append(q)
    return out


def mean_sd(values):
    m = statistics.fmean(values)
    sd = statistics.stdev(values) if len(values) > 1 else float("nan")
    return m, sd


def fmt(x, digits=4):
    if abs(x) >= 1000:
        return f"{x:.0f}"
    return f"{x:.{digits}g}"


def main():
    old, new = sys.argv[1], sys.argv[2]
    names = sys.argv[3:5] if len(sys.argv) >= 5 else ["old", "new"]
    a, b = packings(old), packings(new)
    for alpha in sorted(set(a) & set(b)):
        pa, pb = a[alpha], b[alpha]
        n = pa[0]["particles"]
        print(f"\nα = {alpha:g}, N = {n:.0f}: {names[0]} {len(pa)} seeds, {names[1]} {len(pb)} seeds\n")
        print(f"| quantity | {names[0]} | {names[1]} | difference | in pooled sd |")
        print("|---|---|---|---|---|")
        for key, label in QUANTITIES:
            ma, sa = mean_sd([p[key] for p in pa])
            mb, sb = mean_sd([p[key] for p in pb])
            pooled = math.sqrt(((0 if math.isnan(sa) else sa) ** 2 + (0 if math.isnan(sb) else sb) ** 2) / 2)
            z = (mb - ma) / pooled if pooled > 0 else float("nan")
            cell = lambda m, s: fmt(m) + ("" if math.isnan(s) else f" ± {fmt(s, 2)}")
            print(f"| {label} | {cell(ma, sa)} | {cell(mb, sb)} | {fmt(mb - ma, 2)} | {z:+.1f} |")


if __name__ == "__main__":
    main()
