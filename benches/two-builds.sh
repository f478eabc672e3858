#!/usr/bin/env bash
# The step rate of two builds of polypack, as the ratio of the second to the first, on the
# same scene and at the same time: each round runs both builds' `profile_step` at once, one
# per core, and swaps the cores the next round, so that a slow stretch of the machine (on
# a shared virtual machine one core often runs at two thirds of the other's speed for
# minutes) falls on both. Both must end in the same state hash (a change that keeps the bits).
# Both runs share the memory bus, as the two workers of a 2-thread step do.
#
# Usage: benches/two-builds.sh REV_A REV_B ROUNDS PROFILE_STEP_ARGS...
#   e.g. benches/two-builds.sh HEAD~1 HEAD 6 results/main-job/alpha-1 18 200 1 fire
# REV_A and REV_B are git revisions (the working tree's uncommitted changes are not built);
# each is built once into target/two-builds/REV (by its commit hash).
set -euo pipefail
cd "$(dirname "$0")/.."
(($# >= 4)) || { sed -n 2,12p "$0"; exit 2; }
rev_a=$1 rev_b=$2 rounds=$3
shift 3
(($(nproc) >= 2)) || { echo "two-builds.sh needs 2 CPUs" >&2; exit 2; }

build() {
  local commit dir
  commit=$(git rev-parse --verify "$1^{commit}")
  dir=target/two-builds/$commit
  if [[ ! -x $dir/profile_step ]]; then
    rm -rf "$dir/src"
    mkdir -p "$dir"
    git worktree add -q -f --detach "$dir/src" "$commit" >/dev/null
    (cd "$dir/src" && CARGO_TARGET_DIR="$PWD/../target" \
      cargo build --release -q -p polypack-host --example profile_step)
    cp "$dir/target/release/examples/profile_step" "$dir/profile_step"
    git worktree remove --force "$dir/src"
    rm -rf "$dir/target"
  fi
  echo "$dir/profile_step"
}
bin_a=$(build "$rev_a")
bin_b=$(build "$rev_b")

out_a=$(mktemp) out_b=$(mktemp)
trap 'rm -f "$out_a" "$out_b"' EXIT
rate() { sed -E 's/.*: ([0-9.e+]+) particle-steps.*/\1/' "$1"; }
ratios=()
for r in $(seq "$rounds"); do
  core_a=$(((r + 1) % 2)) core_b=$((r % 2))
  taskset -c "$core_a" "$bin_a" "$@" >"$out_a" 2>/dev/null &
  pid_a=$!
  taskset -c "$core_b" "$bin_b" "$@" >"$out_b" 2>/dev/null &
  pid_b=$!
  wait "$pid_a" "$pid_b"
  hash_a=$(sed 's/.*hash //' "$out_a") hash_b=$(sed 's/.*hash //' "$out_b")
  [[ $hash_a == "$hash_b" ]] || { echo "round $r: hashes differ: $hash_a $hash_b" >&2; exit 1; }
  a=$(rate "$out_a") b=$(rate "$out_b")
  ratio=$(python3 -c "print(f'{$b / $a:.3f}')")
  ratios+=("$ratio")
  echo "round $r: $rev_a $a, $rev_b $b particle-steps/s (A on CPU $core_a), ratio $ratio, hash $hash_a"
done
python3 - "${ratios[@]}" <<'EOF'
import statistics, sys
v = [float(x) for x in sys.argv[1:]]
print(f"B/A: median {statistics.median(v):.3f} of {len(v)} rounds (min {min(v):.3f}, max {max(v):.3f})")
EOF
