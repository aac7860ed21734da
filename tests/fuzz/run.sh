#!/usr/bin/env bash
# Builds the fuzz preset (clang + libFuzzer + ASan/UBSan) and runs the spec
# fuzzer over the seed corpus for a bounded number of inputs:
#   tests/fuzz/run.sh [RUNS]     (default 20000; CI runs this through ctest)
# Longer by hand: tests/fuzz/run.sh 2000000
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-20000}
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp tests/fuzz/corpus/* "$work/"
# -timeout: any one input over 10 s is a hang; -rss_limit_mb bounds memory.
./build-fuzz/tests/fuzz/spec_fuzz -runs="$runs" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
  -dict=tests/fuzz/spec.dict "$work" 2>&1 | tail -5
