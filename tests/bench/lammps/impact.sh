#!/usr/bin/env bash
# Peer check of one contact (docs/performance.md): a 200 um ice sphere hits an
# equal free one at rest, in snowpile (`run impact`, TARGET_SPHERE) and in
# Debian's LAMMPS (impact.in), with the laws of the pile comparison
# (compare.sh). Prints, for each case, both codes' normal and tangential
# restitution of the contact points and the mover's spin at the end. A case is
# VN,VT (m/s; run until the grains part) or VN,VT,W,STEPS (the mover spins at
# W rad/s about y; both codes run STEPS steps: a slow impact sticks and the
# rolling law brakes the spin).
#   tests/bench/lammps/impact.sh [CASE ...]     (default: the validation set)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
cli=${SNOWPILE_BUILD_DIR:-$root/build}/client/snowpile
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
[ $# -gt 0 ] || set -- 0.03,0 0.1,0 0.54,0 0.05,0.05 0.1,0.02 0.3,0.05 0.54,0.05 0.3,0.3 \
  0.02,0,300,50 0.02,0,300,200 0.02,0,300,900
dt=2.1365516740061667e-06  # the step of impact.in and of snowpile's plan at these speeds
matched=(--set impact.target=TARGET_SPHERE --set impact.radius_m=200e-6 --set impact.restitution=0.6
  --set impact.sliding_friction=0.1 --set impact.rolling_friction=0.1
  --set impact.numerics.youngs_modulus_scale=0.001
  --set impact.contact.jkr_detachment=JKR_DETACH_MAX_TENSION
  --set impact.contact.friction_cap=FRICTION_CAP_SHIFTED_PULLOFF
  --set impact.contact.tangential_slip=SLIP_TOTAL_FORCE
  --set impact.contact.integrator=INTEGRATOR_VELOCITY_VERLET
  --set impact.contact.rolling=ROLLING_SDS --set impact.contact.sds_rolling_stiffness_n_m=1.31
  --set impact.contact.sds_rolling_damping_n_s_m=8.5e-5 --set impact.contact.restitution=RESTITUTION_CONSTANT)
printf "%-6s %-6s %-4s %-5s | %-26s | %-26s\n" vn vt w steps "snowpile e_n e_t w(rad/s)" "lammps e_n e_t w(rad/s)"
for case in "$@"; do
  IFS=, read -r vn vt w steps <<< "$case"
  w=${w:-0}; steps=${steps:-1000}
  # Until the grains part (2 ms), or exactly STEPS steps.
  if [ "$w" = 0 ]; then until=0.002; else until=$(python3 -c "print(($steps - 0.5) * $dt)"); fi
  snow=$("$cli" run impact "${matched[@]}" --set impact.normal_speed_m_s=$vn --set impact.tangential_speed_m_s=$vt \
    --set impact.angular_speed_rad_s=$w --set impact.max_time_s=$until \
    --json --quiet | python3 -c "import json, sys; r = json.load(sys.stdin)['impact']; print('%.4f %.4f %.2f' % (r.get('normal_restitution', 0), r.get('tangential_restitution', 0), r.get('rebound_angular_speed_rad_s', 0)))")
  (cd "$work" && lmp -in "$here/impact.in" -var vn "$vn" -var vt "$vt" -var w "$w" -var steps "$steps" -log none > /dev/null)
  lmp_out=$(python3 - "$work/impact.dump" "$vn" "$vt" "$w" <<'PY'
import sys
rows = open(sys.argv[1]).read().split("ITEM: ATOMS")[1].strip().split("\n")[1:]
atoms = {int(r.split()[0]): [float(v) for v in r.split()[1:]] for r in rows}
vn, vt, w, radius = float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), 200e-6
vt_in = vt - w * radius  # the mover's lowest point: v + (0, w, 0) x (0, 0, -r)
def contact_point(a, arm_z):  # v + w x (0, 0, arm_z)
    v, w = a[0:3], a[3:6]
    return (v[0] + w[1] * arm_z, v[1] - w[0] * arm_z, v[2])
low, top = contact_point(atoms[1], -radius), contact_point(atoms[2], radius)
rel = [low[k] - top[k] for k in range(3)]
spin = sum(w * w for w in atoms[1][3:6]) ** 0.5
print("%.4f %.4f %.2f" % (rel[2] / vn, rel[0] / vt_in if vt_in != 0 else 0.0, spin))
PY
)
  printf "%-6s %-6s %-4s %-5s | %-26s | %-26s\n" "$vn" "$vt" "$w" "$steps" "$snow" "$lmp_out"
done
