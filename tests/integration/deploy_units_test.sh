#!/usr/bin/env bash
# The systemd units in deploy/ parse (systemd-analyze verify, pointed at this
# build's binaries) and keep their protections: an unprivileged dynamic user, a
# read-only system, no new privileges, no capabilities.
set -euo pipefail
src=$1 daemon=$2 web=$3
command -v systemd-analyze > /dev/null || { echo "no systemd-analyze: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed "s|/usr/local/bin/snowpiled|$daemon|" "$src/deploy/snowpiled.service" > "$tmp/snowpiled.service"
sed "s|/usr/local/bin/snowpile-web|$web|" "$src/deploy/snowpile-web.service" > "$tmp/snowpile-web.service"
for unit in snowpiled snowpile-web; do
  systemd-analyze verify "$tmp/$unit.service"
  for line in DynamicUser=yes ProtectSystem=strict ProtectHome=yes NoNewPrivileges=yes "CapabilityBoundingSet=$" \
              PrivateTmp=yes; do
    grep -Eq "^$line" "$tmp/$unit.service" || { echo "$unit.service lacks $line"; exit 1; }
  done
done
grep -q "^StateDirectory=snowpile" "$tmp/snowpiled.service"
echo "deploy units: both verify and keep their protections"
