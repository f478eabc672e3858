#!/usr/bin/env bash
# The Python package as a user gets it: builds the abi3 wheel with maturin (PyPI, pinned, in
# a venv under target/), installs it into a fresh virtual environment, and runs pytest there
# against the CLI built from the same tree (python/tests).
# Usage: python/run-tests.sh
set -euo pipefail
cd "$(dirname "$0")/.."
tools=target/python-tools
if [ ! -x "$tools/bin/maturin" ]; then
  python3 -m venv "$tools"
  "$tools/bin/pip" install -q "maturin==1.16.0"
fi
cargo build --release -q -p polypack-host --bin host
rm -rf target/wheels
(cd python && "../$tools/bin/maturin" build --release --quiet --out ../target/wheels)
fresh=$(mktemp -d)
trap 'rm -rf "$fresh"' EXIT
python3 -m venv "$fresh/venv"
"$fresh/venv/bin/pip" install -q target/wheels/polypack-*.whl "pytest==8.4.2"
POLYPACK_HOST="$PWD/target/release/host" "$fresh/venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
