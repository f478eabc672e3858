#!/usr/bin/env bash
# What transparent huge pages give a large system: the one-thread step with glibc's malloc
# asking for them (GLIBC_TUNABLES=glibc.malloc.hugetlb=1, glibc 2.35 or later, with THP in
# "madvise" or "always" mode) against the same run without, alternating, so that drifting
# machine load hits both alike. The bits are the same (where memory lies changes no result).
#
# Scene: the main job's α = 1 packing (3000 spheres) tiled TILE × TILE (18: 972,000 spheres).
# Each rate is that of the steps between an S1- and an S2-step call, so that loading, the
# tiling and the first list build drop out.
#
# Usage: benches/huge-pages.sh [TILE] [S1] [S2] [ROUNDS]   (default 18, 50, 200, 3).
set -euo pipefail
cd "$(dirname "$0")/.."
tile=${1:-18}
s1=${2:-50}
s2=${3:-200}
rounds=${4:-3}
cargo build --release -q -p polypack-host --example profile_step
bin=target/release/examples/profile_step
dir=results/main-job/alpha-1
echo "THP mode: $(cat /sys/kernel/mm/transparent_hugepage/enabled 2>/dev/null || echo unknown)"
seconds() { # TUNABLES STEPS -> wall seconds of one call
  local start end
  start=$(date +%s.%N)
  GLIBC_TUNABLES=$1 "$bin" "$dir" "$tile" "$2" 1 >/dev/null
  end=$(date +%s.%N)
  python3 -c "print($end - $start)"
}
plain=() huge=()
for _ in $(seq "$rounds"); do
  for t in "" glibc.malloc.hugetlb=1; do
    a=$(seconds "$t" "$s1")
    b=$(seconds "$t" "$s2")
    rate=$(python3 -c "print($tile * $tile * 3000 * ($s2 - $s1) / ($b - $a))")
    if [ -z "$t" ]; then plain+=("$rate"); else huge+=("$rate"); fi
  done
done
python3 - "$tile" "${plain[*]}" "${huge[*]}" <<'PY'
import statistics, sys
tile = int(sys.argv[1])
plain, huge = ([float(x) for x in a.split()] for a in sys.argv[2:4])
print(f"{tile * tile * 3000} spheres, one thread, particle-steps/s, {len(plain)} rounds")
print("| round | without | with huge pages | ratio |")
print("|---|---|---|---|")
for k, (p, h) in enumerate(zip(plain, huge), 1):
    print(f"| {k} | {p:.3e} | {h:.3e} | {h / p:.2f} |")
print(f"| median | {statistics.median(plain):.3e} | {statistics.median(huge):.3e} | "
      f"{statistics.median(h / p for p, h in zip(plain, huge)):.2f} |")
PY
