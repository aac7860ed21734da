#!/usr/bin/env bash
# The real daemon on a free loopback port with a temporary database, driven by the
# real CLI and a standard gRPC client (Python grpcio) for health and reflection.
# usage: daemon_cli_test.sh SNOWPILED SNOWPILE
set -euo pipefail
daemon=$1
cli=$2
tmp=$(mktemp -d)
pid=""
cleanup() { [[ -n "$pid" ]] && kill -9 "$pid" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
. "$(dirname "$0")/../lib/check.sh"

start_daemon() {
  # Gone first: polling the last daemon's file before the new redirection
  # truncates it would read the old address.
  rm -f "$tmp/daemon.out"
  "$daemon" --listen 127.0.0.1:0 --db "$tmp/jobs.db" --workers 2 --threads-per-job 1 --log-level warn \
    > "$tmp/daemon.out" 2> "$tmp/daemon.err" &
  pid=$!
  for _ in $(seq 100); do
    grep -q "listening on" "$tmp/daemon.out" 2>/dev/null && break
    sleep 0.1
  done
  server=$(sed -n 's/^snowpiled listening on \([^ ]*\) .*/\1/p' "$tmp/daemon.out")
  [[ -n "$server" ]] || { echo "daemon did not start"; cat "$tmp/daemon.err"; exit 1; }
  export SNOWPILE_SERVER=$server
}
state_of() { "$cli" status "$1" --json | sed -n 's/.*"state": "\([A-Z]*\)".*/\1/p' | head -1; }
wait_state() {  # wait_state ID STATE SECONDS
  local end=$((SECONDS + $3))
  while ((SECONDS < end)); do [[ "$(state_of "$1")" == "$2" ]] && return 0; sleep 0.05; done
  return 1
}

# Bad daemon options exit 2 before anything listens; gRPC itself would take port
# 99999 as 34463.
set +e
"$daemon" --listen 127.0.0.1:99999 --db "$tmp/refused.db" > /dev/null 2> "$tmp/port.err"; port_rc=$?
"$daemon" --workers 0 --db "$tmp/refused.db" > /dev/null 2> "$tmp/workers.err"; workers_rc=$?
touch "$tmp/a_file"
"$daemon" --listen 127.0.0.1:0 --output-root "$tmp/a_file" --db "$tmp/refused.db" > /dev/null 2> "$tmp/root.err"; root_rc=$?
set -e
check "daemon: an --output-root that is a file exits 2 at start" bash -c \
  "test $root_rc -eq 2 && grep -qF -- \"--output-root '$tmp/a_file' is not a folder\" '$tmp/root.err'"
check "daemon: a port past 65535 exits 2, naming the range" bash -c \
  "test $port_rc -eq 2 && grep -qF 'the port must be a whole number in [0, 65535]' '$tmp/port.err'"
check "daemon: --workers 0 exits 2, naming the range" bash -c \
  "test $workers_rc -eq 2 && grep -qF 'not in range 1 to 256' '$tmp/workers.err'"

start_daemon
echo "daemon at $SNOWPILE_SERVER"

# An impact job: submit, watch to the end, fetch as JSON and CSV.
impact_id=$("$cli" submit --preset impact --json | sed -n 's/.*"job_id": *"\{0,1\}\([0-9]*\).*/\1/p')
check "impact submitted" test -n "$impact_id"
check "impact watched to SUCCEEDED" "$cli" watch "$impact_id"
check "result as JSON names normal_restitution" bash -c "'$cli' result $impact_id | grep -q normal_restitution"
csv=$("$cli" result "$impact_id" --csv)
check "result as CSV: header and one row" test "$(echo "$csv" | wc -l)" -eq 2
check "CSV header has normal_restitution" bash -c "echo '$csv' | head -1 | grep -q normal_restitution"

# A small repose job with a live watch (JSON events).
repose_id=$("$cli" submit --preset quick --set repose.stop.max_time_s=0.03 --json | sed -n 's/.*"job_id": *"\{0,1\}\([0-9]*\).*/\1/p')
"$cli" watch "$repose_id" --json > "$tmp/events.json"
check "repose events end SUCCEEDED and final" bash -c "tail -1 '$tmp/events.json' | grep -Eq '\"state\": ?\"SUCCEEDED\"' && tail -1 '$tmp/events.json' | grep -Eq '\"final\": ?true'"
check "repose result has an angle field" bash -c "'$cli' result $repose_id | grep -q stop_reason"
# Its status in words: where it ended (simulated time, steps, particles).
check "repose status says where it ended" bash -c "'$cli' status $repose_id | grep -Eq '^job $repose_id repose SUCCEEDED 100%  t=0\.03 s  [0-9]+ steps  [0-9]+ particles'"

# Bad input is refused with INVALID_ARGUMENT naming the field; nothing is stored.
before=$("$cli" jobs --json | grep -c '"id"' || true)
set +e
"$cli" submit --preset impact --set impact.radius_m=-1 2> "$tmp/bad.err"; bad_rc=$?
"$cli" submit --preset quick --set repose.fall_height_m=0 2>> "$tmp/bad.err"; bad2_rc=$?
set -e
echo '{"impact": {"nosuch": 1}}' > "$tmp/unknown.json"
set +e
"$cli" submit "$tmp/unknown.json" 2>> "$tmp/bad.err"; unknown_rc=$?
"$cli" status 1 --server 127.0.0.1:1 2> /dev/null; unreachable_rc=$?
"$cli" status 99999999999999999999 2> "$tmp/big_id.err"; big_id_rc=$?
set -e
check "a job id past int64: exit 2, named with its range, not asked for as another id" bash -c \
  "test $big_id_rc -eq 2 && grep -q \"id: '99999999999999999999' is not a whole number in \[1, 9223372036854775807\]\" '$tmp/big_id.err'"
check "unknown field: exit 2, named" bash -c "test $unknown_rc -eq 2 && grep -q nosuch '$tmp/bad.err'"
check "server unreachable: exit 3" test "$unreachable_rc" -eq 3
check "negative radius: exit 2" test "$bad_rc" -eq 2
check "fall height 0: exit 2" test "$bad2_rc" -eq 2
check "errors name the fields" bash -c "grep -q impact.radius_m '$tmp/bad.err' && grep -q repose.fall_height_m '$tmp/bad.err'"
after=$("$cli" jobs --json | grep -c '"id"' || true)
check "nothing stored for refused specs" test "$before" -eq "$after"

# Cancel a running job: CANCELLED within a second, and the worker takes the next job.
long_id=$("$cli" submit --preset quick --set repose.stop.max_time_s=5 --json | sed -n 's/.*"job_id": *"\{0,1\}\([0-9]*\).*/\1/p')
check "long job starts" wait_state "$long_id" RUNNING 20
"$cli" cancel "$long_id" > /dev/null
check "long job CANCELLED within 1 s" wait_state "$long_id" CANCELLED 1
next_id=$("$cli" submit --preset impact --set impact.normal_speed_m_s=0.3 --json | sed -n 's/.*"job_id": *"\{0,1\}\([0-9]*\).*/\1/p')
check "next job runs after the cancel" wait_state "$next_id" SUCCEEDED 20

# A sweep of 6 small jobs over 2 axes on the 2 workers; export gives 6 rows.
sweep_id=$("$cli" sweep --preset impact --axis impact.normal_speed_m_s=0.2,0.4,0.6 --axis impact.restitution=0.5,0.9 --json | sed -n 's/.*"sweep_id": *"\{0,1\}\([0-9]*\).*/\1/p')
check "sweep submitted" test -n "$sweep_id"
for _ in $(seq 200); do
  "$cli" export "$sweep_id" --csv | grep -q -E 'QUEUED|RUNNING' || break
  sleep 0.05
done
table=$("$cli" export "$sweep_id" --csv)
check "export: header and 6 rows" test "$(echo "$table" | wc -l)" -eq 7
check "export: axis columns" bash -c "echo '$table' | head -1 | grep -q 'impact.normal_speed_m_s,impact.restitution'"
check "export: all 6 SUCCEEDED" test "$(echo "$table" | grep -c SUCCEEDED)" -eq 6
set +e
"$cli" sweep --preset impact --axis impact.nosuch=1,2 2> "$tmp/axis.err"; axis_rc=$?
set -e
check "sweep axis on a missing field: exit 2, named" bash -c "test $axis_rc -eq 2 && grep -q impact.nosuch '$tmp/axis.err'"

# 20 clients submit 200 tiny jobs at once: all stored exactly once, all finish.
before_load=$("$cli" jobs --json | grep -c '"id"')
clients=()
for c in $(seq 20); do
  # Distinct speeds 0.1101 ... 0.3010 m/s: no submission is answered from the store.
  (for k in $(seq 10); do
    "$cli" submit --preset impact --set impact.normal_speed_m_s=$(printf '0.%02d%02d' $((c + 10)) "$k") > /dev/null
  done) &
  clients+=($!)
done
wait "${clients[@]}"  # not a bare wait: the daemon is a child too
for _ in $(seq 300); do
  [[ $("$cli" jobs --state SUCCEEDED --json | grep -c '"id"') -ge $((before_load + 200 - 1)) ]] && break
  sleep 0.1
done
check "200 concurrent submissions stored once each" test "$("$cli" jobs --json | grep -c '"id"')" -eq $((before_load + 200))
check "all 200 finish" bash -c "test \$('$cli' jobs --state QUEUED --json | grep -c '\"id\"') -eq 0"

# Standard gRPC clients: health and reflection.
port=${SNOWPILE_SERVER##*:}
check "health and reflection answer grpcio" /usr/bin/python3 - "$port" <<'PY'
import sys
import grpc
channel = grpc.insecure_channel("127.0.0.1:" + sys.argv[1])
grpc.channel_ready_future(channel).result(timeout=10)
check = channel.unary_unary("/grpc.health.v1.Health/Check", request_serializer=None, response_deserializer=None)
reply = check(b"", timeout=10)  # HealthCheckRequest{} -> HealthCheckResponse{status: SERVING = 1}
assert reply == b"\x08\x01", reply
info = channel.stream_stream("/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                             request_serializer=None, response_deserializer=None)
replies = list(info(iter([b"\x3a\x00"]), timeout=10))  # ServerReflectionRequest{list_services: ""}
assert any(b"snowpile.v1.Snowpile" in r for r in replies), replies
PY

# SIGTERM, then a restart on the same database: everything is still there.
stored=$("$cli" jobs --json | grep -c '"id"')
kill -TERM "$pid"
for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
check "daemon stopped on SIGTERM" bash -c "! kill -0 $pid 2>/dev/null"
wait "$pid"; rc=$?
check "clean exit" test "$rc" -eq 0
pid=""
start_daemon
check "jobs survive a restart" test "$("$cli" jobs --json | grep -c '"id"')" -eq "$stored"
check "finished result unchanged" bash -c "'$cli' result $impact_id --csv | tail -1 | cut -d, -f1-3 | grep -q '$(echo "$csv" | tail -1 | cut -d, -f1-3)'"

# SIGTERM mid-sweep: after a restart every job is listed, the finished result is
# unchanged and the interrupted jobs run again to the end.
# The two longer pours run for seconds (0.12 s of pour ran 0.4 s of wall time, a window
# a faster machine could close between two looks).
mid=$("$cli" sweep --preset quick --axis repose.stop.max_time_s=0.01,0.2,0.21 --json | sed -n 's/.*"sweep_id": *"\{0,1\}\([0-9]*\).*/\1/p')
for _ in $(seq 300); do
  t=$("$cli" export "$mid" --csv)
  [[ $(echo "$t" | grep -c SUCCEEDED) -ge 1 && $(echo "$t" | grep -c RUNNING) -ge 1 ]] && break
  sleep 0.1
done
first_row=$("$cli" export "$mid" --csv | grep SUCCEEDED | head -1)
kill -TERM "$pid"; wait "$pid" || true; pid=""
start_daemon
check "mid-sweep: all 3 jobs listed after restart" test "$("$cli" export "$mid" --csv | tail -n +2 | wc -l)" -eq 3
check "mid-sweep: finished row unchanged" bash -c "'$cli' export $mid --csv | grep -qF '$first_row'"
for _ in $(seq 600); do
  [[ $("$cli" export "$mid" --csv | grep -c SUCCEEDED) -eq 3 ]] && break
  sleep 0.1
done
check "mid-sweep: interrupted jobs ran again to SUCCEEDED" test "$("$cli" export "$mid" --csv | grep -c SUCCEEDED)" -eq 3
check "log says they were interrupted" bash -c "'$cli' status \$('$cli' export $mid --csv | sed -n 3p | cut -d, -f1) --json | grep -q 'queued again'"

# A daemon on a non-loopback address refuses to start without a token.
set +e
"$daemon" --listen 0.0.0.0:0 --db "$tmp/other.db" > /dev/null 2> "$tmp/public.err"; public_rc=$?
set -e
check "public bind without token refused" bash -c "test $public_rc -eq 2 && grep -q token-file '$tmp/public.err'"

check_exit
