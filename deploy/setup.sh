#!/usr/bin/env bash
# Installs every Debian package snowpile's build and tests need. Idempotent and
# non-interactive: safe to run on every CI start and on a developer's machine.
#   deploy/setup.sh          build + test dependencies
#   deploy/setup.sh --peers  also the peer codes used in comparisons (lammps)
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libsqlite3-dev sqlite3 libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libcpp-httplib-dev nlohmann-json3-dev libssl-dev
  python3 python3-grpcio python3-protobuf
  chromium fonts-dejavu-core
)
# Node.js and npm for the browser tests: the machine's own when it has them.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)
if [[ "${1:-}" == "--peers" ]]; then
  packages+=(lammps)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done

if ((${#missing[@]})); then
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -q
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
echo "setup: all ${#packages[@]} packages present"

# playwright-core for tests/web, from the committed lock file; it drives
# /usr/bin/chromium and downloads no browser of its own.
web_tests="$(dirname "$0")/../tests/web"
if [[ ! -d "$web_tests/node_modules/playwright-core" || "$web_tests/package-lock.json" -nt "$web_tests/node_modules" ]]; then
  (cd "$web_tests" && npm ci --no-audit --no-fund --loglevel=error)
fi
echo "setup: tests/web node modules present"
