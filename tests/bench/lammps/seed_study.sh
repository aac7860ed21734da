#!/usr/bin/env bash
# The small pile's angle in both codes over many seeds (docs/performance.md, "The
# small pile in both codes"): `compare.sh SEED --angles` for each seed, two at a
# time by default, both piles measured by `snowpile measure`. Prints one CSV row a
# seed (sorted, once all have run; stderr shows each seed's as it ends) and then,
# for the angle (draw_stats.py) and the grains on the platform, the means, the
# spread over seeds, and the mean difference with its standard error.
# Wall times are not kept: runs share the machine. SMALL_PILE_MAX_TIME_S, passed on to
# compare.sh, runs each seed to its pile's end (docs/small-pile-end-seed-study.csv:
# SMALL_PILE_MAX_TIME_S=3, seeds 8-157, 101 min on two cores).
#   [SMALL_PILE_MAX_TIME_S=S] tests/bench/lammps/seed_study.sh FIRST LAST [JOBS] > study.csv
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
first=${1:?first seed}
last=${2:?last seed}
jobs=${3:-2}
if (( last < first )); then
  echo "seed_study.sh: LAST ($last) must be at least FIRST ($first)" >&2
  exit 2
fi
rows=$(mktemp)
done_file=$(mktemp)
total=$(( last - first + 1 ))
trap 'rm -f "$rows" "$done_file"' EXIT

one_seed() {  # seed -> "seed,snowpile angle,lammps angle,snowpile grains,lammps grains"
  local out row
  out=$("$here/compare.sh" "$1" --angles 2>&1)
  row=$(awk -v seed="$1" '
    /^lammps measured by snowpile:.*spheres on the platform/ { lg = $6 }
    /^lammps measured by snowpile: +angle_of_repose_deg / { la = $NF }
    /^snowpile measured again:.*spheres on the platform/ { sg = $5 }
    /^snowpile measured again: +angle_of_repose_deg / { sa = $NF }
    END { if (sa == "" || la == "") exit 1; print seed "," sa "," la "," sg "," lg }' <<< "$out") || {
    echo "seed $1: no angle in compare.sh's output:" >&2
    tail -5 <<< "$out" >&2
    return 1
  }
  echo "$row"
  # The rows reach stdout sorted, at the end: the progress goes to stderr as each
  # seed ends (a study of 150 seeds runs for hours).
  # Noted and counted under one lock: two seeds ending together would otherwise
  # both count the other's line.
  local count
  count=$(flock "$done_file" bash -c 'echo "$1" >> "$2" && wc -l < "$2"' _ "$1" "$done_file")
  echo "$(date +%T) seed $1 done ($count of $total): ${row#*,}" >&2
}
export -f one_seed
export here done_file total
{
  echo "seed,snowpile_angle_deg,lammps_angle_deg,snowpile_platform_grains,lammps_platform_grains"
  seq "$first" "$last" | xargs -P "$jobs" -I{} bash -c 'one_seed {}' | sort -t, -k1,1n
} | tee "$rows"
# A spread and a standard error need two seeds: one seed's row is all there is.
if (( $(wc -l < "$rows") < 3 )); then
  echo "# one seed: no spread over seeds to give (run two or more for the statistics)"
  exit 0
fi
# The angles' statistics are draw_stats.py's (other draws of these seeds compare
# through it); the grain counts are this study's alone.
python3 "$here/draw_stats.py" "$rows" | sed 's/^/# angle of repose: /'
python3 - "$rows" <<'PY'
import csv, statistics as st, sys
rows = list(csv.DictReader(open(sys.argv[1])))
n = len(rows)
s = [float(r["snowpile_platform_grains"]) for r in rows]
l = [float(r["lammps_platform_grains"]) for r in rows]
d = [x - y for x, y in zip(s, l)]
print(f"# grains on the platform over {n} seeds: snowpile {st.mean(s):.1f} +- {st.stdev(s):.1f}, "
      f"LAMMPS {st.mean(l):.1f} +- {st.stdev(l):.1f}, snowpile - LAMMPS {st.mean(d):+.2f} "
      f"+- {st.stdev(d) / n ** 0.5:.2f} (standard error), snowpile more in {sum(x > 0 for x in d)} of {n}")
PY
