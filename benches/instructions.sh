#!/usr/bin/env bash
# Instructions per particle-step of the one-thread step, by callgrind (repeatable, unlike
# timings on a shared machine): the quick sweep's packing at each α, tiled 3 × 3 × 3, stepped
# S1 and S2 steps in two runs; the difference of their instruction counts over
# (S2 − S1) · N leaves out the loading, the first step and the list build.
#   benches/instructions.sh [ALPHAS] [S1] [S2] [fire]      (default "1 5" 10 30)
# With `fire`, FIRE iterations of the relaxation's model (undamped) instead of dynamic steps.
# Prints, per α, the instructions per particle-step and the state hash after S2 steps (the
# hash must not change when an optimisation keeps the bits).
set -euo pipefail
alphas=${1:-1 5}
s1=${2:-10}
s2=${3:-30}
mode=${4:-}
cd "$(dirname "$0")/.."
cargo build --release -q -p polypack-host --example profile_step
bin=target/release/examples/profile_step
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
count() { # DIR STEPS -> "instructions hash"
    valgrind --tool=callgrind --callgrind-out-file="$tmp/out" "$bin" "$1" 3 "$2" 1 $mode > "$tmp/stdout" 2> "$tmp/stderr"
    local ir
    ir=$(grep -m1 '^summary:' "$tmp/out" | awk '{print $2}')
    echo "$ir $(grep -o 'hash [0-9a-f]*' "$tmp/stdout" | awk '{print $2}') $(grep -o '^[0-9]* spheres' "$tmp/stdout" | awk '{print $1}')"
}
printf '%-6s %-22s %s\n' alpha instructions/particle-step "hash after $s2 steps"
for a in $alphas; do
    read -r i1 _ n < <(count "results/quick/alpha-$a" "$s1")
    read -r i2 h _ < <(count "results/quick/alpha-$a" "$s2")
    per=$(( (i2 - i1) / ((s2 - s1) * n) ))
    printf '%-6s %-22s %s\n' "$a" "$per" "$h"
done
