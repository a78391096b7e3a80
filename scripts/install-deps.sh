#!/usr/bin/env bash
# Installs the Debian 12 packages alma needs. Idempotent: does nothing when all are present.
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
)
missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
echo "install-deps: installing ${missing[*]}"
"${sudo_cmd[@]}" apt-get update -q
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
