#!/usr/bin/env bash
# Peer comparison (docs/performance.md): the small pile in snowpile and in
# Debian's LAMMPS (deploy/setup.sh --peers), one after the other, one thread
# each, the same particles, laws and step; both piles measured by `snowpile
# measure`. Prints one line per run: wall time, steps, particle-steps per
# second, angle. --angles skips the second snowpile run (freezing on), which
# only the timing needs. --snowpile-only runs and measures snowpile's pile alone
# (freezing off), with any further `--set`s after it: another draw of a seed whose
# LAMMPS angle is known (snowpile_draw.sh). --contacts is --angles, then LAMMPS
# once more, untimed, counting its contacts every step: both codes' time a
# contact-step, and their ratio, which a seed's draw moves less than the ratio a
# particle-step (docs/performance.md, twenty-eighth round).
# SMALL_PILE_MAX_TIME_S raises the scene's 0.5 s limit: at 3 s the pour runs to its
# end, where snowpile's stop rule finds the pile no longer growing (about 1 s),
# and LAMMPS pours and settles for the same times (docs/performance.md, fortieth
# round).
#   [SMALL_PILE_MAX_TIME_S=S] tests/bench/lammps/compare.sh [SEED] [--angles | --contacts | --snowpile-only [--set K=V ...]]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
cli=${SNOWPILE_BUILD_DIR:-$root/build}/client/snowpile
seed=${1:-7}
mode=${2:-}
extra_sets=("${@:3}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# snowpile set to LAMMPS's laws: JKR breaking at maximum tension, the sliding
# and rolling caps on |F_ne + 2F_c|, the sliding limit on spring plus dashpot
# with the spring reset (SLIP_TOTAL_FORCE), LAMMPS's spring-dashpot-slider
# rolling with its constants (ROLLING_SDS, k_roll 1.31 N/m, gamma_roll
# 8.5e-5 N s/m), constant restitution 0.6, dashpots on the half-step velocities
# (classic velocity Verlet, as LAMMPS's nve/sphere), no drag, and a platform of
# fixed 200 um ice grains (LAMMPS's granular walls cannot do JKR in SI units),
# so one law, ice-ice, acts everywhere in both codes. Two-grain impacts with
# these settings agree with LAMMPS to 1e-3, spin braked by rolling included
# (tests/bench/lammps/impact.sh, tests/validation/lammps_peer_test.cpp).
matched=(--set seed=$seed --set repose.numerics.threads=1 --set repose.drag=false
  --set repose.platform_grain_radius_m=200e-6
  --set repose.contact.jkr_detachment=JKR_DETACH_MAX_TENSION
  --set repose.contact.friction_cap=FRICTION_CAP_SHIFTED_PULLOFF
  --set repose.contact.tangential_slip=SLIP_TOTAL_FORCE
  --set repose.contact.integrator=INTEGRATOR_VELOCITY_VERLET
  --set repose.contact.rolling=ROLLING_SDS --set repose.contact.sds_rolling_stiffness_n_m=1.31
  --set repose.contact.sds_rolling_damping_n_s_m=8.5e-5 --set repose.contact.restitution=RESTITUTION_CONSTANT
  --set 'repose.interactions[0].restitution=0.6')
[ -z "${SMALL_PILE_MAX_TIME_S:-}" ] || matched+=(--set "repose.stop.max_time_s=$SMALL_PILE_MAX_TIME_S")

run_snowpile() {  # label, extra sets...
  local label=$1; shift
  "$cli" run repose --spec "$root/tests/bench/small_pile.json" "${matched[@]}" "$@" --json --quiet --output "$work/$label" > "$work/$label.json"
  python3 - "$work/$label.json" "$label" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); s = r["stats"]; p = r["repose"]
# ns a contact-step: speed per unit of the draw's contact work (docs/performance.md, twenty-seventh round).
print(f"snowpile {sys.argv[2]}: wall {s['wall_time_s']:.2f} s, {int(s['steps'])} steps, "
      f"{s['particle_steps_per_s'] / 1e6:.2f}M particle-steps/s, {int(s['contact_steps'])} contact-steps, "
      f"{1e9 / s['contact_steps_per_s']:.1f} ns a contact-step, pour {p['pour_time_s']:.3f} s, "
      f"angle {p['angle_of_repose_deg']:.1f} +- {p['angle_of_repose_std_deg']:.1f} deg, {int(p['pile_particle_count'])} grains")
PY
}

measure() {  # particle file, label: the pile on the 6 mm platform, as `snowpile measure` sees it
  "$cli" measure "$1" --platform-diameter-m 0.006 | sed "s/^/$2: /" | head -3
}

run_snowpile freezing-off --set repose.freezing.enabled=false ${extra_sets[@]+"${extra_sets[@]}"}
if [ "$mode" = --snowpile-only ]; then
  measure "$work/freezing-off/final.vtp" "snowpile measured again"
  exit 0
fi
[ "$mode" = --angles ] || [ "$mode" = --contacts ] || run_snowpile freezing-on --set repose.freezing.enabled=true
pour_s=$(python3 -c "import json; print(json.load(open('$work/freezing-off.json'))['repose']['pour_time_s'])")
settle_s=$(python3 -c "import json; r=json.load(open('$work/freezing-off.json')); print(r['stats']['simulated_time_s'] - r['repose']['pour_time_s'])")

cd "$work"
cp "$here/grain.mol" .
# The platform's grains as snowpile placed them (the type after the poured ones).
python3 - "$work/freezing-off/final.vtp" > carpet.lmp <<'PY'
import re, sys
vtp = open(sys.argv[1]).read()
def array(name):
    m = re.search(r'Name="%s"[^>]*>([^<]*)<' % name, vtp)
    return m.group(1).split()
types = [int(t) for t in array("type")]
xyz = [float(v) for v in array("Points")]
platform_type = max(types)
for i, t in enumerate(types):
    if t == platform_type:
        print("create_atoms 2 single %.17g %.17g %.17g units box" % tuple(xyz[3 * i:3 * i + 3]))
PY
echo "platform grains: $(wc -l < carpet.lmp)"
start=$(date +%s.%N)
lmp -in "$here/small_pile.in" -var pour_s "$pour_s" -var settle_s "$settle_s" -var seed "$seed" -log lammps.log > /dev/null
end=$(date +%s.%N)
# LAMMPS's dump to the CSV that `snowpile measure` reads.
awk 'BEGIN { print "x,y,z,radius" } /^ITEM: ATOMS/ { on = 1; next } on { print $1 "," $2 "," $3 "," $4 }' final.dump > lammps.csv
python3 - "$start" "$end" lammps.log <<'PY'
import re, sys
t = float(sys.argv[2]) - float(sys.argv[1])
log = open(sys.argv[3]).read()
loops = re.findall(r"Loop time of ([0-9.e+-]+) on 1 procs for (\d+) steps with (\d+) atoms", log)
steps = sum(int(s) for _, s, _ in loops)
# Atom-steps from the thermo lines (atoms every 10,000 steps) integrated over the run.
rows = [(int(a), int(b)) for a, b in re.findall(r"^\s+(\d+)\s+[0-9.e+-]+\s+(\d+)\s", log, re.M)]
atom_steps = sum((rows[i + 1][0] - rows[i][0]) * 0.5 * (rows[i][1] + rows[i + 1][1]) for i in range(len(rows) - 1))
loop = sum(float(x) for x, _, _ in loops)
print(f"lammps: wall {t:.1f} s (loops {loop:.1f} s), {steps} steps, {atom_steps / loop / 1e6:.2f}M particle-steps/s")
PY
measure lammps.csv "lammps measured by snowpile"
measure "$work/freezing-off/final.vtp" "snowpile measured again"
[ "$mode" = --contacts ] || exit 0
# The same run again (the same bits: the compute only reads), counting. LAMMPS
# counts a contact while the spheres overlap; snowpile's contact-steps also hold
# JKR contacts pulled apart but not yet broken, so LAMMPS's count is the smaller by
# those and its time a contact-step the larger.
mkdir counted && cp grain.mol carpet.lmp counted/ && cd counted
lmp -in "$here/small_pile.in" -var pour_s "$pour_s" -var settle_s "$settle_s" -var seed "$seed" \
  -var count_contacts 1 -log lammps.log > /dev/null
python3 - contacts.txt ../lammps.log "$work/freezing-off.json" <<'PY'
import json, re, sys
per_step = {}
for line in open(sys.argv[1]):
    if not line.startswith("#"):
        step, twice = line.split()
        per_step[int(step)] = float(twice)  # a run's first step is written twice: once is kept
if per_step.get(0, 0.0) != 0.0:
    sys.exit("compare.sh: the platform's grains touch each other at step 0; this count would hold them")
contact_steps = sum(per_step.values()) / 2  # each contact is counted at both of its spheres
loop = sum(float(x) for x in re.findall(r"Loop time of ([0-9.e+-]+) on 1 procs", open(sys.argv[2]).read()))
s = json.load(open(sys.argv[3]))["stats"]
lammps_ns, snowpile_ns = 1e9 * loop / contact_steps, 1e9 * s["wall_time_s"] / int(s["contact_steps"])
print(f"lammps: {contact_steps:.0f} contact-steps (overlapping), {lammps_ns:.1f} ns a contact-step (the timed loops); "
      f"snowpile: {int(s['contact_steps'])} contact-steps, {snowpile_ns:.1f} ns; snowpile / lammps a contact-step: "
      f"{lammps_ns / snowpile_ns:.2f}x")
PY
