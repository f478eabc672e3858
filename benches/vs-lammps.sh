#!/usr/bin/env bash
# polypack against LAMMPS on the same dense scene, in one run, on this machine.
#
# Scene: the committed 3000-sphere packings of results/quick (α = 1 and 5), tiled 3 × 3 to
# 27,000 spheres, exported as a LAMMPS data file (atom_style sphere, SI units) by the
# lammps_scene example. Same k_n, time step, skin; damping = critical for two smallest spheres
# (polypack's default cap; LAMMPS takes one γ_n for all pairs, exact at α = 1); walls at z = 0
# and at the packing's top (fixed in LAMMPS, under the load in polypack: one body, no cost).
# LAMMPS has no frictionless granular style: gran/hooke and granular hooke run with
# k_t = γ_t = μ = 0, and nve/sphere integrates the (unused) rotations.
#
# Usage: benches/vs-lammps.sh [STEPS]   (default 1000). Prints a Markdown table.
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-1000}
if ! command -v lmp >/dev/null; then
  apt-get update -qq && apt-get install -y -qq lammps >/dev/null
fi
cargo build --release -q -p polypack-host --examples
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
# The one-process runs share one pinned core: this VM's two cores often run at different
# speeds for minutes, which would otherwise land in the ratio.
pin=(taskset -c "$(($(nproc) - 1))")

lammps_rate() { # input file, procs -> atom-steps/s
  local out
  if [ "$2" = 1 ]; then
    out=$("${pin[@]}" lmp -in "$1" -log none -screen none >/dev/null; cat "$work/log")
  else
    out=$(mpirun --allow-run-as-root --oversubscribe -np "$2" lmp -in "$1" -log none -screen none >/dev/null; cat "$work/log")
  fi
  awk '/^Loop time of/ { printf "%.3e", $12 * $9 / $4 }' <<<"$out"
}

printf '| alpha | LAMMPS gran/hooke 1 proc | LAMMPS granular hooke 1 proc | LAMMPS gran/hooke 2 procs | polypack 1 thread | polypack 2 threads | polypack 1 / gran/hooke 1 |\n'
printf '|---|---|---|---|---|---|---|\n'
for alpha in 1 5; do
  dir=results/quick/alpha-$alpha
  declare -A v=()
  while read -r key value; do v[$key]=$value; done < <(
    target/release/examples/lammps_scene "$dir" 3 "$work/scene.data")
  for style in hooke granular; do
    if [ $style = hooke ]; then
      pair="pair_style gran/hooke ${v[kn]} 0 ${v[gamma_n]} 0 0 0
pair_coeff * *"
      wall="hooke ${v[kn]} 0 ${v[gamma_n]} 0 0 0"
    else
      pair="pair_style granular
pair_coeff * * hooke ${v[kn]} ${v[gamma_n]} tangential linear_nohistory 0 0 damping mass_velocity"
      wall="granular hooke ${v[kn]} ${v[gamma_n]} tangential linear_nohistory 0 0 damping mass_velocity"
    fi
    cat > "$work/in.$style" <<IN
log $work/log
units si
atom_style sphere
boundary p p f
newton off
comm_modify vel yes
read_data $work/scene.data
neighbor ${v[skin]} bin
neigh_modify delay 0 every 1 check yes
$pair
fix walls all wall/gran $wall zplane 0.0 ${v[top]}
fix integrate all nve/sphere
timestep ${v[dt]}
run $steps
IN
  done
  l1=$(lammps_rate "$work/in.hooke" 1)
  lg=$(lammps_rate "$work/in.granular" 1)
  l2=$(lammps_rate "$work/in.hooke" 2)
  rate() { ${2:+"${pin[@]}"} target/release/examples/profile_step "$dir" 3 "$steps" "$1" | sed -E 's/.*steps: ([0-9.e+-]+) particle.*/\1/'; }
  p1=$(rate 1 pinned)
  p2=$(rate 2)
  ratio=$(awk -v a="$p1" -v b="$l1" 'BEGIN { printf "%.2f", a / b }')
  printf '| %s | %s | %s | %s | %s | %s | %s× |\n' "$alpha" "$l1" "$lg" "$l2" "$p1" "$p2" "$ratio"
done
