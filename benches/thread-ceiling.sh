#!/usr/bin/env bash
# How much of the machine the 2-thread step uses: the 2-thread step against the single-thread
# step, and against two independent single-thread runs at once (no shared data, no barriers:
# what two cores give this kernel here, the ceiling any threading could reach).
#
# Scene: the committed 3000-sphere packing of results/quick/alpha-A, tiled 3 × 3 to 27,000
# spheres (as the criterion bench `step`). Rounds alternate the three runs, so drifting machine
# load hits all alike; the table gives medians.
#
# Usage: benches/thread-ceiling.sh [ALPHA] [STEPS] [ROUNDS]   (default 1, 300, 7).
set -euo pipefail
cd "$(dirname "$0")/.."
alpha=${1:-1}
steps=${2:-300}
rounds=${3:-7}
cargo build --release -q -p polypack-host --example profile_step
bin=target/release/examples/profile_step
dir=results/quick/alpha-$alpha
rate() { "$bin" "$dir" 3 "$steps" "$1" | sed 's/.*steps: //; s/ particle-steps.*//'; }
one=() two=() pair=()
for _ in $(seq "$rounds"); do
  one+=("$(rate 1)")
  two+=("$(rate 2)")
  a=$(mktemp)
  rate 1 >"$a" &
  b=$(rate 1)
  wait
  pair+=("$(python3 -c "print($(cat "$a") + $b)")")
  rm -f "$a"
done
python3 - "$alpha" "$steps" "${one[*]}" "${two[*]}" "${pair[*]}" <<'PY'
import statistics, sys
alpha, steps = sys.argv[1], sys.argv[2]
one, two, pair = ([float(x) for x in a.split()] for a in sys.argv[3:6])
m1, m2, mp = (statistics.median(x) for x in (one, two, pair))
print(f"alpha {alpha}, 27,000 spheres, {steps} steps per run, {len(one)} rounds (medians, particle-steps/s)")
print("| run | median | min | max | ratio to 1 thread |")
print("|---|---|---|---|---|")
for name, xs, m in (("1 thread", one, m1), ("2 threads", two, m2), ("two 1-thread runs at once (sum)", pair, mp)):
    print(f"| {name} | {m:.3e} | {min(xs):.3e} | {max(xs):.3e} | {m / m1:.2f} |")
print(f"2-thread speedup {m2 / m1:.2f}x; machine ceiling {mp / m1:.2f}x; the threading reaches {m2 / mp:.0%} of the ceiling")
PY
