#!/usr/bin/env bash
# Two or more builds of dem_bench timed in turn on one benchmark, many short runs
# each, for a host whose speed swings between runs (docs/performance.md,
# forty-first round: the same 10^3 bed 0.304-0.551 ms in one sitting). Each round
# runs every binary once, in the order given, pinned to one core; the summary gives
# each binary's fastest runs (the host's quiet moments) and, against the first
# binary, the ratios of the runs of the same round (median and quartiles).
#   tests/bench/bench_ab.sh [-n ROUNDS] [-t MIN_TIME_S] [-c CORE] FILTER BIN_A BIN_B [BIN ...]
#   e.g. tests/bench/bench_ab.sh -n 30 'SettledBed/particles:1000/threads:1/shuffled:0/reorder:0' \
#          /tmp/dem_bench_before build/tests/bench/dem_bench
# FILTER should pick one benchmark. The runs' rows (binary, benchmark, time in the
# benchmark's unit) go to standard output first, then the summary.
set -euo pipefail
rounds=20 min_time=0.2 core=1
while getopts "n:t:c:h" opt; do
  case $opt in
    n) rounds=$OPTARG ;;
    t) min_time=$OPTARG ;;
    c) core=$OPTARG ;;
    *) sed -n '2,13p' "$0"; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -lt 3 ]; then
  sed -n '2,13p' "$0" >&2
  exit 2
fi
filter=$1
shift
bins=("$@")
for bin in "${bins[@]}"; do
  [ -x "$bin" ] || { echo "bench_ab.sh: $bin is not an executable" >&2; exit 2; }
done
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
for ((r = 1; r <= rounds; ++r)); do
  for ((i = 0; i < ${#bins[@]}; ++i)); do
    bin=${bins[i]}
    # Google Benchmark's own MinTime in a registration wins over the flag; the row
    # keeps the benchmark's first time column.
    taskset -c "$core" "$bin" --benchmark_filter="$filter" --benchmark_min_time="$min_time" 2>/dev/null |
      awk -v b="$i" -v r="$r" '/^BM_/ { print r, b, $1, $2 }' | tee -a "$rows"
  done
done
python3 - "$rows" "$@" <<'PY'
import collections
import statistics
import sys

rows, bins = sys.argv[1], sys.argv[2:]
times = collections.defaultdict(dict)  # (benchmark, binary index) -> {round: time}
for line in open(rows):
    rnd, b, name, t = line.split()
    times[(name, int(b))][int(rnd)] = float(t)
for name in sorted({n for n, _ in times}):
    print(f"\n{name}")
    base = times.get((name, 0), {})
    for b, path in enumerate(bins):
        runs = times.get((name, b), {})
        if not runs:
            continue
        fastest = sorted(runs.values())[:8]
        line = f"  {path}: {len(runs)} runs, fastest {' '.join(f'{t:g}' for t in fastest)}"
        if b > 0:
            ratios = sorted(runs[r] / base[r] for r in runs if r in base)
            if len(ratios) >= 2:
                q = statistics.quantiles(ratios, n=4)
                line += f"; against the first, round by round: median {q[1]:.4f} (quartiles {q[0]:.4f}, {q[2]:.4f})"
        print(line)
PY
