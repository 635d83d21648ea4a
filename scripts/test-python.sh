#!/usr/bin/env bash
# The Python package's tests, after `cargo test`: a venv of its own (target/python-venv),
# the package built from this checkout as a wheel in the test profile (it reuses what cargo
# test compiled: Cargo.toml's dev-dependencies say how), pytest, and the notebook run as a
# plain script.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-compile -r python/requirements-test.txt
rm -rf target/python-wheel
"$venv/bin/maturin" build --quiet --profile dev --out target/python-wheel
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps target/python-wheel/dropcast-*.whl
# The tests compare the package's outputs with the command line's, as `cargo test` built it.
export DROPCAST_BIN="$PWD/target/debug/dropcast"
[ -x "$DROPCAST_BIN" ] || { echo "error: $DROPCAST_BIN is missing: run cargo test first" >&2; exit 2; }
"$venv/bin/python" -m pytest -q python/tests
MPLBACKEND=Agg "$venv/bin/python" docs/notebooks/wheat_and_drift.py target/notebook
