#!/usr/bin/env bash
# Builds of dem_bench timed in turn, many short runs each, for a host whose speed
# swings between runs (docs/performance.md, forty-first round: the same 10^3 bed
# 0.304-0.551 ms in one sitting). Each round runs every binary once, in the order
# given, pinned to one core; the summary gives each binary's best runs (the host's
# quiet moments) and, against the first binary, the ratios of the runs of the same
# round (median and quartiles). A ratio above 1 is dearer.
#   tests/bench/bench_ab.sh [-n ROUNDS] [-t MIN_TIME_S] [-c CORE|none] [-k COUNTER] [-b] FILTER BIN [BIN ...]
#   -k COUNTER  compare that counter of the rows instead of the time; a rate (printed
#               with /s) is compared as its cost, 1/rate. Google Benchmark divides a
#               rate by the main thread's CPU time, so compare a team of two by its time
#   -b          also compare each benchmark FILTER picks against the first it picks,
#               within each run: one build's 10^5 bed against its 10^3 bed, seconds
#               apart (docs/performance.md, forty-second round)
#   -c none     no pinning (a team of two threads needs both cores)
#   e.g. tests/bench/bench_ab.sh -n 30 'SettledBed/particles:1000/threads:1/shuffled:0/reorder:0' \
#          /tmp/dem_bench_before build/tests/bench/dem_bench
#        tests/bench/bench_ab.sh -n 10 -b -k particle_steps_per_s \
#          'SettledBed/particles:(1000|100000)/threads:1/shuffled:0/reorder:0' build/tests/bench/dem_bench
# Without -b, FILTER should pick one benchmark and two binaries are needed. The runs'
# rows (round, binary, benchmark, time in the benchmark's unit, the compared value)
# go to standard output first, then the summary.
set -euo pipefail
usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1' "$0" >&2; exit 2; }  # the comment above
rounds=20 min_time=0.2 core=1 counter="" within=0
while getopts "n:t:c:k:bh" opt; do
  case $opt in
    n) rounds=$OPTARG ;;
    t) min_time=$OPTARG ;;
    c) core=$OPTARG ;;
    k) counter=$OPTARG ;;
    b) within=1 ;;
    *) usage ;;
  esac
done
shift $((OPTIND - 1))
[ $# -ge $((3 - within)) ] || usage
filter=$1
shift
bins=("$@")
for bin in "${bins[@]}"; do
  [ -x "$bin" ] || { echo "bench_ab.sh: $bin is not an executable" >&2; exit 2; }
done
pin=(taskset -c "$core")
[ "$core" != none ] || pin=()
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
for ((r = 1; r <= rounds; ++r)); do
  for ((i = 0; i < ${#bins[@]}; ++i)); do
    bin=${bins[i]}
    # Google Benchmark's own MinTime in a registration wins over the flag; the row
    # keeps the benchmark's first time column and the counter asked for.
    "${pin[@]}" "$bin" --benchmark_filter="$filter" --benchmark_min_time="$min_time" 2>/dev/null |
      awk -v b="$i" -v r="$r" -v counter="$counter" '/^BM_/ {
        value = $2
        if (counter != "") {
          value = ""
          for (f = 1; f <= NF; ++f) if (index($f, counter "=") == 1) value = substr($f, length(counter) + 2)
          if (value == "") { print "bench_ab.sh: " $1 " has no counter " counter > "/dev/stderr"; exit 3 }
        }
        print r, b, $1, $2, value
      }' | tee -a "$rows"
  done
done
if [ ! -s "$rows" ]; then
  echo "bench_ab.sh: '$filter' picks no benchmark (Google Benchmark's names end in their settings, such as /min_time:2.000)" >&2
  exit 2
fi
python3 - "$rows" "$within" "$@" <<'PY'
import collections
import re
import statistics
import sys

rows, within, bins = sys.argv[1], sys.argv[2] == "1", sys.argv[3:]
SCALE = {"": 1.0, "n": 1e-9, "u": 1e-6, "m": 1e-3, "k": 1e3, "M": 1e6, "G": 1e9}


def cost(text):
    """A row's value as a cost, and whether it was a rate: a rate ("2.7M/s") as 1/rate."""
    m = re.fullmatch(r"([-+0-9.eE]+)([numkMG]?)(/s)?", text)
    if not m:
        sys.exit(f"bench_ab.sh: cannot read the value {text!r}")
    value = float(m[1]) * SCALE[m[2]]
    return (1.0 / value if m[3] else value), m[3] is not None


def against(these, base):
    """The runs' costs over the base's of the same round: median and quartiles, or
    None with fewer than two rounds in common."""
    ratios = [these[r][0] / base[r][0] for r in these if r in base]
    if len(ratios) < 2:
        return None
    q = statistics.quantiles(ratios, n=4)
    return f"median {q[1]:.4f} (quartiles {q[0]:.4f}, {q[2]:.4f})"


runs = collections.defaultdict(dict)  # (benchmark, binary index) -> {round: (cost, shown value)}
order = []  # benchmarks in the order the runs printed them
is_rate = False
for line in open(rows):
    rnd, b, name, _, value = line.split()
    c, is_rate = cost(value)
    runs[(name, int(b))][int(rnd)] = (c, value)
    if name not in order:
        order.append(name)
for name in order:
    print(f"\n{name}")
    base = runs.get((name, 0), {})
    for b, path in enumerate(bins):
        these = runs.get((name, b), {})
        if not these:
            continue
        best = [v for _, v in sorted(these.values())[:8]]
        line = f"  {path}: {len(these)} runs, {'best' if is_rate else 'fastest'} {' '.join(best)}"
        summary = against(these, base) if b > 0 else None
        if summary:
            line += f"; against the first, round by round: {summary}"
        print(line)
if within and len(order) > 1:
    print(f"\nagainst {order[0]}, run by run")
    for b, path in enumerate(bins):
        first = runs.get((order[0], b), {})
        for name in order[1:]:
            summary = against(runs.get((name, b), {}), first)
            if summary:
                print(f"  {path}: {name}: {summary}")
PY
