#!/usr/bin/env bash
# Who may use a daemon on a non-loopback address, inside a network namespace of
# our own (10.77.0.1, reachable only from inside it): it refuses
# to start without a token; no token and a wrong token are refused on every
# call (exit 5) and store nothing; the right token works, over TLS too.
# Exit 77 (ctest: skipped) where this machine cannot make a namespace.
set -uo pipefail
daemon=$1 cli=$2
if [[ "${SNOWPILE_IN_NETNS:-}" != 1 ]]; then
  unshare --net true 2>/dev/null || { echo "auth test: cannot make a network namespace here: skipped"; exit 77; }
  SNOWPILE_IN_NETNS=1 exec unshare --net bash "$0" "$@"
fi

. "$(dirname "$0")/../lib/check.sh"
tmp=$(mktemp -d)
pid=""
trap '[[ -n "$pid" ]] && kill "$pid" 2>/dev/null; rm -rf "$tmp"' EXIT

ip link set lo up
# A private, non-loopback address; on lo, since this kernel may lack dummy and veth.
ip addr add 10.77.0.1/32 dev lo
addr=10.77.0.1

"$daemon" --listen $addr:0 --db "$tmp/a.db" > "$tmp/refused.out" 2>&1; rc=$?
check "a public bind without a token is refused (exit 2)" test $rc -eq 2
check "  and says why" grep -q "not a loopback address: give --token-file" "$tmp/refused.out"
"$daemon" --listen 0.0.0.0:0 --db "$tmp/a.db" > /dev/null 2>&1; rc=$?
check "0.0.0.0 without a token is refused" test $rc -eq 2
"$daemon" --listen 127.evil.example:0 --db "$tmp/a.db" > /dev/null 2>&1; rc=$?
check "a host name that merely starts with 127. is not loopback" test $rc -eq 2

echo "s3cret-$RANDOM$RANDOM" > "$tmp/token"
token=$(cat "$tmp/token")
start() {
  local db=$1; shift
  # One output file per daemon: polling a file the previous daemon wrote, before
  # the new one's redirection truncates it, would read the old port.
  out="$tmp/$db.out"
  "$daemon" --listen $addr:0 --db "$tmp/$db" --token-file "$tmp/token" "$@" > "$out" 2> "$tmp/$db.err" &
  pid=$!
  for _ in $(seq 600); do grep -q listening "$out" 2>/dev/null && break; sleep 0.05; done
  port=$(sed -n 's/.*listening on [^ ]*:\([0-9]*\).*/\1/p' "$out")
  [[ -n "$port" ]] || { echo "daemon did not start:"; cat "$tmp/$db.err"; }
}
stop() { kill "$pid"; wait "$pid" 2>/dev/null; pid=""; }

start a.db
export SNOWPILE_SERVER=$addr:$port
check "daemon with a token serves $addr:$port" test -n "$port"
"$cli" jobs > /dev/null 2> "$tmp/e1"; rc=$?
check "no token: refused, exit 5" test $rc -eq 5
check "  UNAUTHENTICATED says what is missing" grep -q "missing authorization" "$tmp/e1"
"$cli" submit --preset impact --token wrong > /dev/null 2> "$tmp/e2"; rc=$?
check "wrong token: submit refused, exit 5" test $rc -eq 5
"$cli" submit --preset impact --token "${token}x" > /dev/null 2>&1; rc=$?
check "token with one extra character: refused" test $rc -eq 5
"$cli" submit --preset impact --token "${token%?}" > /dev/null 2>&1; rc=$?
check "token one character short: refused" test $rc -eq 5
check "right token: listed, and nothing was stored" bash -c "'$cli' jobs --json --token '$token' > '$tmp/list' && ! grep -q '\"id\"' '$tmp/list'"
id=$("$cli" submit --preset impact --token "$token")
check "right token: submit works" test -n "$id"
stop

# TLS: a self-signed certificate for the address.
openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj "/CN=snowpile-test" \
  -addext "subjectAltName=IP:$addr" -keyout "$tmp/key.pem" -out "$tmp/cert.pem" > /dev/null 2>&1
start b.db --tls-cert "$tmp/cert.pem" --tls-key "$tmp/key.pem"
export SNOWPILE_SERVER=$addr:$port
check "TLS + right token: works" bash -c "'$cli' submit --preset impact --json --token '$token' --tls-ca '$tmp/cert.pem' > '$tmp/tls.out' 2>&1; grep -q job_id '$tmp/tls.out' || { cat '$tmp/tls.out'; false; }"
"$cli" jobs --token wrong --tls-ca "$tmp/cert.pem" > /dev/null 2>&1; rc=$?
check "TLS + wrong token: exit 5" test $rc -eq 5
timeout 20 "$cli" jobs --token "$token" > /dev/null 2>&1; rc=$?
check "plaintext to a TLS daemon: no answer (exit 3)" test $rc -eq 3
stop

check_exit
