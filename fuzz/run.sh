#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ (not part of CI): the robot and scenario parsers with
# their validation (parse_files), the planner on arbitrary scenarios (plan), the spatial
# tracker on arbitrary UR5 scenarios (spatial_plan) and the URDF reader on arbitrary text (urdf).
#
#   fuzz/run.sh [RUNS]          # default 1000000 executions per target
#
# Needs cargo-fuzz (`cargo install cargo-fuzz`); on stable Rust the nightly flags libFuzzer
# needs are enabled with RUSTC_BOOTSTRAP=1. Corpora grow in fuzz/corpus/<target>/ (seeded from
# fuzz/seeds/), crashes land in fuzz/artifacts/<target>/. The sanitizer is off: the code is
# safe Rust, so the search looks for panics, hangs and overflowing numbers, at full speed.
# A run longer than 300 s counts as a hang: the planner's work budgets keep its slowest legal
# scenarios (excursion bounds that cannot be met, under acceleration limits) at ~15–45 s here.
# To see the scenario of a finding: FFSR_FUZZ_PRINT=1 fuzz/target/*/release/plan ARTIFACT
set -euo pipefail
cd "$(dirname "$0")"
runs="${1:-1000000}"
export RUSTC_BOOTSTRAP=1
status=0
mkdir -p logs
for target in parse_files plan spatial_plan urdf; do
    mkdir -p "corpus/$target"
    seeds=()
    if [ -d "seeds/$target" ]; then seeds=("seeds/$target"); fi
    echo "== $target: $runs runs (log: fuzz/logs/$target.log)"
    if ! cargo fuzz run -s none -O --no-trace-compares "$target" "corpus/$target" "${seeds[@]}" -- \
        -runs="$runs" -timeout=300 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 \
        > "logs/$target.log" 2>&1; then
        status=1
        echo "   FAILED: see fuzz/logs/$target.log and fuzz/artifacts/$target/"
    fi
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb|Done [0-9]+ runs" "logs/$target.log" || true
done
exit "$status"
