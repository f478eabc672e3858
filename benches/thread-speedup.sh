#!/usr/bin/env bash
# The 2-thread speedup of the criterion bench `step`: `step/alphaA` and `step-2-threads/alphaA`
# (27,000 spheres, 20 steps per iteration) run in alternation, each its own criterion run,
# for several rounds. The single-thread rate of this virtual machine drifts by up to 1.6×
# within minutes (one virtual CPU at a time is slow), so one criterion run of each says
# little; rounds next to each other in time see the same machine, and the table gives each
# round's ratio and the medians.
#
# Usage: benches/thread-speedup.sh [ALPHAS] [ROUNDS]   (default "1 5", 5).
set -euo pipefail
cd "$(dirname "$0")/.."
alphas=${1:-"1 5"}
rounds=${2:-5}
cargo bench --bench step --no-run -q 2>/dev/null
# The median of criterion's estimate, in ms.
median_ms() {
  POLYPACK_BENCH_ALPHAS=$2 cargo bench -q --bench step -- --exact "$1/alpha$2" --noplot 2>/dev/null |
    awk '/time:/ { v = $(NF-3); u = $(NF-2);
      f = (u == "s") ? 1000 : (u == "ms") ? 1 : (u == "µs" || u == "us") ? 0.001 : 0;
      print v * f; exit }'
}
for a in $alphas; do
  one=() two=()
  for _ in $(seq "$rounds"); do
    one+=("$(median_ms step "$a")")
    two+=("$(median_ms step-2-threads "$a")")
  done
  python3 - "$a" "${one[*]}" "${two[*]}" <<'PY'
import statistics, sys
alpha = sys.argv[1]
one, two = ([float(x) for x in a.split()] for a in sys.argv[2:4])
ratios = [o / t for o, t in zip(one, two)]
print(f"alpha {alpha}: criterion medians per 20-step iteration, ms, {len(one)} rounds")
print("| round | 1 thread | 2 threads | speedup |")
print("|---|---|---|---|")
for k, (o, t, r) in enumerate(zip(one, two, ratios), 1):
    print(f"| {k} | {o:.1f} | {t:.1f} | {r:.2f} |")
m1, m2 = statistics.median(one), statistics.median(two)
print(f"| median | {m1:.1f} | {m2:.1f} | {statistics.median(ratios):.2f} (ratio of medians {m1 / m2:.2f}) |")
PY
done
