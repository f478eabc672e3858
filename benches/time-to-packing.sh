#!/usr/bin/env bash
# Time to a finished packing, FIRE (the default end) against the damped protocol, side by
# side: one `host run` per seed and method, from placement to the finished packing, with its
# steps, wall time and rate; then the medians, their ratio, and the FIRE median against the
# target (N = 2000, α = 1 in at most 100k steps and 10 s on one core).
#
# Usage: benches/time-to-packing.sh [ALPHA] [PARTICLES] [SEEDS] [THREADS] [METHODS]
#        (default 1, 2000, "1 2 3", 1, "fire damped"). Run it on an otherwise idle machine;
#        the methods alternate per seed, so drifting machine load hits both alike.
set -euo pipefail
cd "$(dirname "$0")/.."
alpha=${1:-1}
particles=${2:-2000}
seeds=${3:-1 2 3}
threads=${4:-1}
methods=${5:-fire damped}
cargo build --release -q -p polypack-host --bin host
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "alpha $alpha, $particles spheres, $threads thread(s)"
echo "| method | seed | steps | wall s | steps/s | phi | z_mech |"
echo "|---|---|---|---|---|---|---|"
for s in $seeds; do
  for m in $methods; do
    start=$(date +%s.%N)
    ./target/release/host run --alpha "$alpha" --particles "$particles" --seed "$s" --force \
      --relax "$m" --threads "$threads" --quiet --out "$work/$m-$s" > "$work/$m-$s.csv"
    end=$(date +%s.%N)
    python3 - "$m" "$s" "$start" "$end" "$work/$m-$s.csv" >> "$work/rows" <<'PY'
import csv, sys
m, s, start, end, path = sys.argv[1:]
row = next(csv.DictReader(open(path)))
wall = float(end) - float(start)
steps = int(row["steps"])
print(f"{m},{s},{steps},{wall:.2f},{row['phi']},{row['z_mech']}")
print(f"| {m} | {s} | {steps} | {wall:.1f} | {steps / wall:.3g} | {row['phi']} | {row['z_mech']} |", file=sys.stderr)
PY
  done
done 2>&1
python3 - "$work/rows" <<'PY'
import statistics, sys
rows = [l.strip().split(",") for l in open(sys.argv[1])]
med = {}
for m in dict.fromkeys(r[0] for r in rows):
    steps = statistics.median(int(r[2]) for r in rows if r[0] == m)
    wall = statistics.median(float(r[3]) for r in rows if r[0] == m)
    med[m] = (steps, wall)
    print(f"{m}: median {steps:.0f} steps, {wall:.1f} s")
if "fire" in med and "damped" in med:
    (fs, fw), (ds, dw) = med["fire"], med["damped"]
    print(f"damped / fire: {ds / fs:.2f}x the steps, {dw / fw:.2f}x the wall time")
if "fire" in med:
    fs, fw = med["fire"]
    print(f"fire against the target (100k steps, 10 s): {fs / 1e5:.2f}x the steps, {fw / 10:.2f}x the time")
PY
