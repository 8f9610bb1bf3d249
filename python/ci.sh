#!/usr/bin/env bash
# CI of the Python package (called by .ci/run after the cargo tests): a fresh virtualenv,
# `pip install ./python` (maturin builds the extension from source with the `wheel` profile),
# the test dependencies from the package registry, then pytest — against the CLI binary the
# cargo tests built.
set -euo pipefail
cd "$(dirname "$0")/.."
export PIP_DISABLE_PIP_VERSION_CHECK=1

venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
# Wall and CPU time of the install (the build dominates; goal < 3 min on a fresh machine).
TIMEFORMAT='python/ci.sh: pip install ./python took %R s wall, %U s user + %S s sys CPU'
time "$venv/bin/pip" install --quiet ./python
"$venv/bin/pip" install --quiet pytest mujoco dask distributed

# The tests compare the package with the CLI's JSON and files.
cargo build --quiet --bin ffsr
export FFSR_BIN="$PWD/target/debug/ffsr"
# Run from the tests folder so the source tree's ffsr/ (without the built extension) does not
# shadow the installed package.
cd python/tests
"$venv/bin/pytest" -q -p no:cacheprovider
