# The bash tests' one check: `check NAME CONDITION...` runs CONDITION, prints
# "ok: NAME" or "FAILED: NAME" and counts the failures; `check_exit` ends the test
# with the count (1 when any failed). Source it: . "$(dirname "$0")/../lib/check.sh"
failures=0
check() {
  local name=$1
  shift
  if "$@"; then echo "ok: $name"; else echo "FAILED: $name"; failures=$((failures + 1)); fi
}
check_exit() {
  if [ "$failures" -eq 0 ]; then echo "all checks passed"; exit 0; fi
  echo "$failures check(s) failed"
  exit 1
}
