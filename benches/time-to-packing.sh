#!/usr/bin/env bash
# Time to a finished packing under the host's default protocol (the target: N = 2000,
# α = 1 in at most 10 s): one `host run` per seed, from placement to the stop criterion,
# with its steps, wall time and rate, and the median against the target.
#
# Usage: benches/time-to-packing.sh [ALPHA] [PARTICLES] [SEEDS] [THREADS]
#        (default 1, 2000, "1 2 3", 1). Run it on an otherwise idle machine.
set -euo pipefail
cd "$(dirname "$0")/.."
alpha=${1:-1}
particles=${2:-2000}
seeds=${3:-1 2 3}
threads=${4:-1}
target=10
cargo build --release -q -p polypack-host --bin host
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
echo "alpha $alpha, $particles spheres, $threads thread(s), default protocol"
echo "| seed | steps | wall s | steps/s | particle-steps/s |"
echo "|---|---|---|---|---|"
times=()
for s in $seeds; do
  start=$(date +%s.%N)
  ./target/release/host run --alpha "$alpha" --particles "$particles" --seed "$s" --force \
    --threads "$threads" --quiet --out "$work/s$s" > "$work/s$s.csv"
  end=$(date +%s.%N)
  steps=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "steps") c = i } NR == 2 { print $c }' "$work/s$s.csv")
  wall=$(python3 -c "print(f'{$end - $start:.1f}')")
  times+=("$wall")
  python3 -c "print(f'| $s | $steps | $wall | {$steps / $wall:.3g} | {$steps * $particles / $wall:.3g} |')"
done
python3 - "$target" "${times[@]}" <<'PY'
import statistics, sys
target = float(sys.argv[1])
t = [float(x) for x in sys.argv[2:]]
m = statistics.median(t)
print(f"median {m:.1f} s: {m / target:.1f}x the {target:.0f} s target")
PY
