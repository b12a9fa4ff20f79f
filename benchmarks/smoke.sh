#!/usr/bin/env bash
# CI smoke: every benchmark runs in its quick mode (figures are printed, never asserted).
set -euo pipefail
cd "$(dirname "$0")/.."
icr-regrasp bench --quick
for b in benchmarks/bench_*.py; do
  case "$b" in benchmarks/bench_build.py|benchmarks/bench_targets.py) continue;; esac  # run by icr-regrasp bench
  echo "+ python $b --quick"
  python "$b" --quick
done
