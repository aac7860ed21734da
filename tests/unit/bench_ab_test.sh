#!/usr/bin/env bash
# tests/bench/bench_ab.sh on a short benchmark: each build's runs and fastest times,
# the ratio against the first build round by round; with -b -k, two benchmarks of
# one build compared run by run on a rate counter; a missing build or too few
# arguments exit 2 with the usage. Times are not checked (a timing is not a test).
# usage: bench_ab_test.sh DEM_BENCH
set -euo pipefail
bench=$1
script=$(dirname "$0")/../bench/bench_ab.sh
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/../lib/check.sh"

cp "$bench" "$tmp/before"
bash "$script" -n 3 -c 0 'BM_ContactLaw/matched:0$' "$tmp/before" "$bench" > "$tmp/out.txt"
cat "$tmp/out.txt"
check "a row a build a round" test "$(grep -c ' BM_ContactLaw/matched:0 ' "$tmp/out.txt")" -eq 6
check "the first build's summary" grep -q "^  $tmp/before: 3 runs, fastest [0-9.e+-]* [0-9.e+-]* [0-9.e+-]*$" "$tmp/out.txt"
check "the second against the first" \
  grep -qE "^  $bench: 3 runs, fastest .*; against the first, round by round: median [0-9.]+ \(quartiles [0-9.]+, [0-9.]+\)$" "$tmp/out.txt"

# One build, two benchmarks compared within each run, on a rate counter.
bash "$script" -n 2 -c none -b -k items_per_second 'BM_ContactLaw/matched:(0|1)$' "$bench" > "$tmp/within.txt"
cat "$tmp/within.txt"
check "a row a benchmark a round, with the counter" \
  test "$(grep -cE '^[12] 0 BM_ContactLaw/matched:[01] [0-9.e+-]+ [0-9.e+-]+[kMG]?/s$' "$tmp/within.txt")" -eq 4
check "a rate's best runs" grep -qE "^  $bench: 2 runs, best [0-9.e+-]+[kMG]?/s [0-9.e+-]+[kMG]?/s$" "$tmp/within.txt"
check "the second benchmark against the first" \
  grep -qE "^  $bench: BM_ContactLaw/matched:1: median [0-9.]+ \(quartiles [0-9.]+, [0-9.]+\)$" "$tmp/within.txt"

set +e
bash "$script" -n 1 -k no_such_counter 'BM_ContactLaw/matched:0$' "$tmp/before" "$bench" > "$tmp/counter.txt" 2>&1
counter_rc=$?
bash "$script" -n 1 'BM_ContactLaw/matched:0$x' "$tmp/before" "$bench" > "$tmp/none.txt" 2>&1
none_rc=$?
bash "$script" 'BM_ContactLaw' "$tmp/before" "$tmp/missing" > "$tmp/missing.txt" 2>&1
missing_rc=$?
bash "$script" 'BM_ContactLaw' "$tmp/before" > "$tmp/short.txt" 2>&1
short_rc=$?
set -e
check "a missing build exits 2" test "$missing_rc" -eq 2
check "naming it" grep -q "$tmp/missing is not an executable" "$tmp/missing.txt"
check "a filter that picks nothing exits 2" test "$none_rc" -eq 2
check "saying so" grep -q "picks no benchmark" "$tmp/none.txt"
check "a counter the rows lack fails" test "$counter_rc" -ne 0
check "naming the counter" grep -q "has no counter no_such_counter" "$tmp/counter.txt"
check "one build alone, without -b, exits 2 with the usage" test "$short_rc" -eq 2
check "the usage" grep -q "bench_ab.sh \[-n ROUNDS\]" "$tmp/short.txt"

check_exit
