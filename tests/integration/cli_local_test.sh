#!/usr/bin/env bash
# snowpile's local commands. `snowpile measure` on a particle file: a cone of known
# slope reads its angle, and each option out of its spec field's range exits 2 naming
# the option and the range. `snowpile run --output` on a file exits 2 before running.
# A run ends with where its wall time went.
# usage: cli_local_test.sh SNOWPILE
set -euo pipefail
cli=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/../lib/check.sh"

# A cone of 100 µm spheres, 45° flanks (height = 4 mm - radius), on the 25 mm platform.
python3 - "$tmp/cone.csv" <<'PY'
import math, sys
r = 1e-4
with open(sys.argv[1], "w") as f:
    f.write("x,y,z,radius\n")
    for i in range(-40, 41):
        for j in range(-40, 41):
            x, y = 2 * r * i, 2 * r * j
            top = 4e-3 - math.hypot(x, y)
            z = r
            while z <= top:
                f.write(f"{x},{y},{z},{r}\n")
                z += 2 * r
PY
out=$("$cli" measure "$tmp/cone.csv" --json)
check "a 45-degree cone reads 45 +- 1 degree" python3 -c "
import json, sys
a = json.loads(sys.argv[1])['angle_of_repose_deg']
sys.exit(0 if abs(a - 45.0) < 1.0 else 1)" "$out"

refused() {  # refused OPTION VALUE EXPECTED-MESSAGE
  local rc=0
  "$cli" measure "$tmp/cone.csv" "$1" "$2" > /dev/null 2> "$tmp/err" || rc=$?
  check "$1 $2: exit 2, '$3'" bash -c "test $rc -eq 2 && grep -qF -- '$3' '$tmp/err'"
}
refused --platform-diameter-m -1 "--platform-diameter-m = -1 is out of range: allowed (0.0001, 0.5] m"
refused --platform-diameter-m nan "--platform-diameter-m = nan is out of range: allowed (0.0001, 0.5] m"
refused --sectors 0 "--sectors = 0 is out of range: allowed [1, 360]"
refused --particle-density-kg-m3 0 "--particle-density-kg-m3 = 0 is out of range: allowed [1, 100000] kg/m^3"
refused --inner-fraction 1 "--inner-fraction = 1 is out of range: allowed [0, 1)"
refused --outer-fraction 0 "--outer-fraction = 0 is out of range: allowed (0, 1]"
refused --inner-fraction 0.95 "--inner-fraction = 0.95 must be below --outer-fraction = 0.9"
touch "$tmp/a_file"
rc=0
"$cli" run impact --output "$tmp/a_file/out" > /dev/null 2> "$tmp/err" || rc=$?
check "run --output under a file: exit 2 before the run, naming --output" bash -c \
  "test $rc -eq 2 && grep -qF -- \"--output '$tmp/a_file/out' is not a folder and cannot be made one\" '$tmp/err'"
rc=0
"$cli" run repose > /dev/null 2> "$tmp/err" || rc=$?
check "run repose without a preset: exit 2, naming --preset and the two piles" bash -c \
  "test $rc -eq 2 && grep -qF -- \"a 'repose' job needs --preset NAME or --spec FILE (--preset quick\" '$tmp/err'"
# The timing breakdown that ends a run, as LAMMPS's: in --json for scripts (zero
# sections are left out, as proto3 JSON leaves out zeros), and as a table.
"$cli" run impact --json > "$tmp/impact.json"
check "run --json: stats.time_breakdown's sections add up to its wall_s, the contact loop inside force" python3 -c "
import json, sys
t = json.load(open(sys.argv[1]))['stats']['time_breakdown']
sections = sum(t.get(k, 0.0) for k in ('force_s', 'neighbor_s', 'drift_s', 'scene_s', 'output_s', 'other_s'))
sys.exit(0 if t['force_s'] > 0 and 0 < t.get('contacts_s', 0.0) < t['force_s'] and all(v >= 0 for v in t.values()) and abs(sections - t['wall_s']) <= 1e-9 * t['wall_s'] else 1)" "$tmp/impact.json"
"$cli" run impact --quiet > "$tmp/impact.txt"
check "run: the table names each section with its share, the contact loop indented under force" bash -c \
  "grep -q \"^where this process's .* s of wall time went\" '$tmp/impact.txt' && grep -qE '^  force .* s +[0-9.]+%' '$tmp/impact.txt' && grep -A1 -E '^  force ' '$tmp/impact.txt' | grep -qE '^    contacts .* s +[0-9.]+%'"
check_exit
