#!/usr/bin/env bash
# Another draw of the small pile's angle over the seeds of a finished
# seed_study.sh, snowpile alone (docs/performance.md, "The small pile in both
# codes"): each seed's pile again with the `--set`s given (a curve-sort
# schedule, say), measured by `snowpile measure`, against that study's LAMMPS
# angle. A pour is chaotic, so any change of summation order gives another pile;
# several draws of the same physics tell how far a 100-seed mean moves.
# Prints one CSV row a seed, then the difference's mean, standard error and 95%
# interval; draw_stats.py combines draws. A seed that gives no angle is named on
# stderr with what compare.sh said; the draw goes on and exits 1 after its summary.
#   tests/bench/lammps/snowpile_draw.sh STUDY.csv JOBS --set K=V ... > draw.csv
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
study=${1:?a seed_study.sh CSV}
jobs=${2:?jobs}
shift 2
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT

one_seed() {  # seed lammps_angle sets... -> "seed,snowpile angle,lammps angle"
  local seed=$1 lammps=$2 out status=0
  shift 2
  out=$("$here/compare.sh" "$seed" --snowpile-only "$@" 2>&1) || status=$?
  awk -v seed="$seed" -v la="$lammps" '
    /^snowpile measured again: +angle_of_repose_deg / { sa = $NF }
    END { if (sa == "") exit 1; print seed "," sa "," la }' <<< "$out" && return 0
  # A seed without an angle names itself with what compare.sh said, and the draw goes on.
  printf 'snowpile_draw.sh: seed %s gave no angle (compare.sh exit %s):\n%s\n' "$seed" "$status" "$out" >&2
  return 1
}
export -f one_seed
export here
# The sets, quoted for the shell xargs starts (none: no words, not an empty one).
sets=""
[ $# -eq 0 ] || sets=$(printf '%q ' "$@")
# The study's seeds and LAMMPS angles, one "seed angle" line each.
seeds=$(grep -v '^#' "$study" | tail -n +2 | cut -d, -f1,3 | tr , ' ')
{
  echo "seed,snowpile_angle_deg,lammps_angle_deg"
  { xargs -P "$jobs" -L 1 bash -c 'one_seed "$@" '"$sets" _ <<< "$seeds" || true; } | sort -t, -k1,1n
} | tee "$rows"
drawn=$(( $(wc -l < "$rows") - 1 ))
missing=$(( $(wc -l <<< "$seeds") - drawn ))
[ "$drawn" -lt 2 ] || python3 "$here/draw_stats.py" "$rows" | sed 's/^/# /'
if [ "$missing" -gt 0 ]; then
  echo "# $missing seed(s) gave no angle (named on stderr); the lines above leave them out"
  exit 1
fi
