#!/usr/bin/env bash
# Two builds of snowpile compared per unit of work on the matched small pile
# (docs/performance.md, twenty-seventh and twenty-eighth rounds). A change that
# alters the bits gives each seed another pour with other contacts, so seconds or
# particle-steps of one seed compare draws, not builds. This runs each seed with
# each build in turn (compare.sh's snowpile line, freezing off, pinned to one core)
# and fits wall = T0 + b_build * contact-steps, T0 shared by both builds: b is each
# build's cost a contact-step, and their difference comes with its standard error.
#   tests/bench/lammps/contact_cost_ab.sh BUILD_DIR_A BUILD_DIR_B [SEED ...] > runs.csv
# BUILD_DIR_x holds client/snowpile (a build folder); seeds default to 7-12. Pin
# it yourself (taskset -c 1 ...) and keep the machine otherwise quiet.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build_a=${1:?build dir A}
build_b=${2:?build dir B}
shift 2
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(7 8 9 10 11 12)
rows=$(mktemp)
trap 'rm -f "$rows"' EXIT
echo "build,seed,wall_s,contact_steps" | tee "$rows"
for seed in "${seeds[@]}"; do
  for build in "$build_a" "$build_b"; do
    SNOWPILE_BUILD_DIR=$build "$here/compare.sh" "$seed" --snowpile-only |
      awk -v b="$build" -v s="$seed" '/^snowpile freezing-off: wall / {
        for (i = 1; i <= NF; ++i) { if ($i == "wall") w = $(i + 1); if ($i == "contact-steps,") c = $(i - 1) }
        print b "," s "," w "," c }' | tee -a "$rows"
  done
done
python3 - "$rows" "$build_a" "$build_b" <<'PY'
import csv, math, sys
rows = list(csv.DictReader(open(sys.argv[1])))
builds = sys.argv[2:4]
# Least squares for [T0, b_a, b_b] by the normal equations (3 x 3), contact-steps in units of 1e9.
design = [[1.0] + [float(r["contact_steps"]) * 1e-9 if r["build"] == b else 0.0 for b in builds] for r in rows]
wall = [float(r["wall_s"]) for r in rows]
if len(rows) < 4 or any(sum(row[k] for row in design) == 0 for k in (1, 2)):
    sys.exit("contact_cost_ab.sh: need at least two seeds with each build")
n = 3
normal = [[sum(d[i] * d[j] for d in design) for j in range(n)] for i in range(n)]
rhs = [sum(d[i] * w for d, w in zip(design, wall)) for i in range(n)]
def solve(matrix, vector):
    m = [row[:] + [v] for row, v in zip(matrix, vector)]
    for c in range(n):
        p = max(range(c, n), key=lambda r: abs(m[r][c]))
        m[c], m[p] = m[p], m[c]
        for r in range(n):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [x - f * y for x, y in zip(m[r], m[c])]
    return [m[i][n] / m[i][i] for i in range(n)]
coef = solve(normal, rhs)
residual = [w - sum(d[i] * coef[i] for i in range(n)) for d, w in zip(design, wall)]
dof = len(rows) - n
variance = sum(r * r for r in residual) / dof if dof > 0 else float("nan")
inverse = [solve(normal, [1.0 if i == j else 0.0 for i in range(n)]) for j in range(n)]  # columns; symmetric
cov = [[variance * inverse[j][i] for j in range(n)] for i in range(n)]
diff = coef[2] - coef[1]
diff_se = math.sqrt(cov[1][1] + cov[2][2] - 2 * cov[1][2])
print(f"# T0 {coef[0]:.3f} s shared, largest residual {max(abs(r) for r in residual):.3f} s, {len(rows)} runs")
for k, b in enumerate(builds):
    print(f"# {b}: {coef[k + 1]:.2f} +- {math.sqrt(cov[k + 1][k + 1]):.2f} ns a contact-step")
print(f"# B - A: {diff:+.2f} +- {diff_se:.2f} ns a contact-step ({100 * diff / coef[1]:+.1f}%)")
PY
