#!/bin/bash
# The whole thesis preset on this machine, as long as it takes (hours on 2 cores), through
# a daemon of its own: it checkpoints every minute, so a reboot or a killed session loses
# at most that. Run the same command again and it resumes where it stopped.
#
#   tests/bench/thesis_full.sh [DIR] [--threads N] [--set K=V ...]
#   tests/bench/thesis_full.sh DIR --summary
#
# DIR (default ~/thesis-run) holds the daemon's database, its checkpoint, a copy of the
# binaries it started with (so a rebuild of build/ cannot change a run half way) and
# progress.log: a line a minute with the unix time, the job's state, simulated time,
# particles and the pile's height, the daemon's CPU seconds, the machine's busy CPU
# seconds and the load.
# The daemon runs under `nice -n 19` (its autogroup too), so other work on the machine
# goes first. The summary states the wall time of each daemon, the CPU time (half of it:
# what two busy threads would have needed on an otherwise idle machine), what other work
# took meanwhile, the cost a simulated ms and what the rest will take
# (tests/bench/thesis_run.py, which also plots it) and, once done, the run's own clock,
# which a resume continues from the checkpoint's (the minutes lost after the last
# checkpoint are not counted twice).
# Port: $SNOWPILE_THESIS_PORT (default 50071), loopback only.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
dir=${1:-$HOME/thesis-run}
[ $# -gt 0 ] && shift
threads=
summary=0
sets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --threads) threads=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --summary) summary=1; shift ;;
    *) echo "thesis_full.sh: unknown argument '$1' (see the comment at the top)" >&2; exit 2 ;;
  esac
done
port=${SNOWPILE_THESIS_PORT:-50071}
server=127.0.0.1:$port
if [ "$summary" = 1 ] && [ ! -s "$dir/progress.log" ]; then
  echo "thesis_full.sh: $dir/progress.log: no such log (start a run with: tests/bench/thesis_full.sh $dir)" >&2
  exit 2
fi
if [ -s "$dir/job.id" ] && { [ -n "$threads" ] || [ ${#sets[@]} -gt 0 ]; }; then
  echo "thesis_full.sh: $dir already holds job $(cat "$dir/job.id"), which resumes as submitted;" \
    "--threads and --set apply to a new DIR" >&2
  exit 2
fi
mkdir -p "$dir/bin"
cd "$dir"

summarize() {
  python3 "$here/tests/bench/thesis_run.py" progress.log
  [ -s result.json ] || return 0
  python3 - result.json <<'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
s, p = r["stats"], r["repose"]
print(f"result: {s['wall_time_s'] / 3600:.2f} h on the run's own clock (summed over resumes), "
      f"{int(s['steps']):,} steps to {s['simulated_time_s']:.3f} s, {p['pile_particle_count']} grains on the "
      f"platform at {p['angle_of_repose_deg']:.1f} ± {p['angle_of_repose_std_deg']:.1f}°, {p['stop_reason']}")
EOF
}
if [ "$summary" = 1 ]; then summarize; exit 0; fi

# The daemon's own command line only: a `pgrep -f` of the same words elsewhere (a
# script stopping the daemon for a timing) would match too, and vanish before its
# /proc entry is read.
daemon_pid() { pgrep -f "^([^ ]*/)?snowpiled --listen $server" | head -1 || true; }
if [ ! -x bin/snowpiled ]; then
  cp "$here/build/server/app/snowpiled" "$here/build/client/snowpile" bin/
  git -C "$here" rev-parse HEAD > bin/REVISION
fi
if [ -z "$(daemon_pid)" ]; then
  setsid nohup nice -n 19 bin/snowpiled --listen "$server" --db "$dir/snowpile.db" >> daemon.out 2>&1 < /dev/null &
  for _ in $(seq 50); do
    bin/snowpile jobs --server "$server" > /dev/null 2>&1 && break
    sleep 0.2
  done
  # With the kernel's autogroups a niced process in a session of its own still gets
  # a fair share against other sessions: lower its session's weight too.
  autogroup=/proc/$(daemon_pid)/autogroup
  [ -w "$autogroup" ] && echo 19 > "$autogroup" 2>/dev/null || true
fi
if [ ! -s job.id ]; then
  bin/snowpile submit --preset thesis --set "repose.numerics.threads=${threads:-2}" ${sets[@]+"${sets[@]}"} \
    --server "$server" | awk '{print $NF}' > job.id
fi
job=$(cat job.id)
tck=$(getconf CLK_TCK)
while true; do
  pid=$(daemon_pid)
  cpu=NA
  [ -n "$pid" ] && cpu=$(awk -v t="$tck" '{print ($14 + $15) / t}' "/proc/$pid/stat" 2>/dev/null || echo NA)
  state=$(bin/snowpile status "$job" --server "$server" --json 2>/dev/null | python3 -c "
import json, sys
d = json.load(sys.stdin)
p = d.get('progress', {})
print(d['state'], p.get('simulated_time_s'), p.get('particles'), 'height=%s' % p.get('pile_height_m', 0))" \
    2>/dev/null || echo "UNREACHABLE None None")
  # The machine's busy CPU seconds so far (/proc/stat: all but idle and iowait),
  # so the summary can tell what other work took while the run went on.
  busy=$(awk -v t="$tck" '/^cpu /{print ($2 + $3 + $4 + $7 + $8 + $9) / t}' /proc/stat)
  echo "$(date +%s) $state cpu=$cpu busy=$busy pid=$pid load=$(cut -d' ' -f1 /proc/loadavg)" >> progress.log
  case "$state" in
    SUCCEEDED*)
      bin/snowpile result "$job" --server "$server" > result.json
      summarize
      exit 0 ;;
    FAILED* | CANCELLED*) echo "thesis_full.sh: job $job ended $state" >&2; exit 4 ;;
    UNREACHABLE*)
      if [ -z "$pid" ]; then
        echo "thesis_full.sh: the daemon is gone; run this again to resume" >&2
        exit 3
      fi ;;
  esac
  sleep 60
done
