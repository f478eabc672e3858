#!/usr/bin/env bash
# The snapshots as the real readers see them: installs OVITO's and VTK's Python packages from
# PyPI (pinned, in a venv under target/), builds a small packing and checks particle count,
# radii, positions, classes and force-chain forces read back (tests/readers/check.py).
# Usage: tests/readers/run.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/readers-venv
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import ovito, vtk" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "ovito==3.17.2" "vtk==9.7.2"
fi
cargo build --release -q -p polypack-host --bin host
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
target/release/host run --alpha 3 --particles 300 --force --quiet --net-tol 0.02 --out "$out" >/dev/null
"$venv/bin/python" tests/readers/check.py "$out/alpha-3"
