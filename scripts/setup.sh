#!/usr/bin/env bash
# Installs everything the build and the tests need on Debian 12 (apt-get only).
# Idempotent: when every package is already installed it does nothing and touches no network.
# Run as root, or as a user with sudo.
set -euo pipefail

packages=(
  g++ cmake ninja-build pkg-config python3 gnuplot-nox
  libeigen3-dev libsqlite3-dev nlohmann-json3-dev libspdlog-dev libgtest-dev libcpp-httplib-dev
  liblzma-dev libssl-dev
  sqlite3 curl jq python3-jsonschema
  clang-14 libclang-rt-14-dev
  slurm-wlm munge
  help2man man-db dpkg-dev file
  chromium
)
# The web page is built with Node.js and npm: the machine's own when it has them, else Debian's.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)

installed() {  # true when dpkg reports the package as fully installed
  [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null || true)" = "install ok installed" ]
}

missing=()
for p in "${packages[@]}"; do
  installed "$p" || missing+=("$p")
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "setup: not root and sudo is not available; run as root" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
"${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup: done"
