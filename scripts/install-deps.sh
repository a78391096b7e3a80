#!/usr/bin/env bash
# Installs the Debian 12 packages alma needs and the npm test tools of tests/bag. Idempotent.
set -euo pipefail
packages=(
  build-essential cmake ccache pkg-config git
  libeigen3-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libspdlog-dev
  libfastrtps-dev fastddsgen fastdds-tools
  libbullet-dev libbullet-extras-dev
  liburdfdom-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  coinor-libipopt-dev libdart-dev
  iproute2 python3-matplotlib
  openssl clang libclang-rt-14-dev
  libzstd-dev liblz4-dev
)
# node + npm for the test-only MCAP validators (tests/bag); keep a node that is already installed.
if ! command -v node > /dev/null || ! command -v npm > /dev/null; then packages+=(nodejs npm); fi
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  echo "install-deps: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi
# npm test tools, pinned by tests/bag/package-lock.json (again only when the lock file changed).
bag_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/bag"
if [ -f "$bag_dir/package-lock.json" ] && { [ ! -f "$bag_dir/node_modules/.package-lock.json" ] ||
    [ "$bag_dir/package-lock.json" -nt "$bag_dir/node_modules/.package-lock.json" ]; }; then
  echo "install-deps: npm ci in tests/bag"
  npm ci --prefix "$bag_dir" --no-audit --no-fund
fi
