#!/usr/bin/env python3
"""Where a sweep's FIRE packings spend their steps, per α: the approach through the gas (to
the first progress line of the compaction), the compaction to the trigger (to the first line
of the relaxation) and the relaxation, from the sweep's `progress.log.gz` (one progress line
per 10,000 steps, so stage starts are to 10k), against a damped sweep's steps in all.

Usage: scripts/fire-stages.py FIRE_SWEEP DAMPED_SWEEP
Prints a Markdown table; α without a finished packing in both sweeps are left out, and a
packing without progress lines in the log counts in the "in all" column only."""
import csv, gzip, pathlib, re, statistics, sys


def finished(sweep):
    """(α, seed) → steps of each finished packing."""
    out = {}
    for p in pathlib.Path(sweep).glob("alpha-*/result.csv"):
        row = next(csv.DictReader(open(p)))
        out[(int(float(row["alpha"])), int(float(row["seed"])))] = int(row["steps"])
    return out


def stage_starts(sweep):
    """(α, seed, stage) → the step of the stage's first progress line."""
    first = {}
    for line in gzip.open(pathlib.Path(sweep) / "progress.log.gz", "rt"):
        m = re.match(r"alpha (\d+) seed (\d+) (\w+) step (\d+)", line)
        if m:
            first.setdefault((int(m[1]), int(m[2]), m[3]), int(m[4]))
    return first


def span(values):
    k = lambda x: f"{x / 1e3:,.0f}k"
    if not values:
        return "–"
    return k(values[0]) if min(values) == max(values) else f"{k(min(values))}–{k(max(values))}"


def main():
    fire, damped = finished(sys.argv[1]), finished(sys.argv[2])
    first = stage_starts(sys.argv[1])
    print("| α | approach | compaction to the trigger | relaxation | FIRE in all | damped in all | FIRE / damped (means) |")
    print("|---|---|---|---|---|---|---|")
    for alpha in sorted({a for a, _ in fire} & {a for a, _ in damped}):
        seeds = sorted(s for a, s in fire if a == alpha)
        logged = [s for s in seeds if (alpha, s, "relaxation") in first and (alpha, s, "compaction") in first]
        approach = [first[(alpha, s, "compaction")] for s in logged]
        compaction = [first[(alpha, s, "relaxation")] - first[(alpha, s, "compaction")] for s in logged]
        relaxation = [fire[(alpha, s)] - first[(alpha, s, "relaxation")] for s in logged]
        total = [fire[(alpha, s)] for s in seeds]
        damped_total = [v for (a, _), v in damped.items() if a == alpha]
        ratio = statistics.fmean(total) / statistics.fmean(damped_total)
        print(f"| {alpha} | {span(approach)} | {span(compaction)} | {span(relaxation)} | {span(total)} | {span(damped_total)} | {ratio:.1f}× |")


if __name__ == "__main__":
    main()
