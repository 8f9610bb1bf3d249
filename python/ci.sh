#!/usr/bin/env bash
# CI of the Python package (called by .ci/run after the cargo tests): a fresh virtualenv,
# `pip install ./python` (maturin builds the extension from source), the test dependencies,
# then pytest — against the CLI binary the cargo tests built.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
start=$(date +%s)
"$venv/bin/pip" install --quiet ./python
echo "python/ci.sh: pip install ./python took $(( $(date +%s) - start )) s"
"$venv/bin/pip" install --quiet pytest mujoco numpy

# The tests compare the package with the CLI's JSON and files.
cargo build --quiet --bin ffsr
export FFSR_BIN="$PWD/target/debug/ffsr"
# Run from the tests folder so the source tree's ffsr/ (without the built extension) does not
# shadow the installed package.
cd python/tests
"$venv/bin/pytest" -q -p no:cacheprovider
