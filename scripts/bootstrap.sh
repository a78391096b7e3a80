#!/usr/bin/env bash
# One-command set-up on a fresh Debian 12 machine: install the Debian packages, build in Release,
# then run the main job (`demo`) or the whole test suite (`test`).
#   ./scripts/bootstrap.sh demo     # the door-push demo (scripts/demo.sh)
#   ./scripts/bootstrap.sh test     # ctest, every test
# Run as root or as a user with sudo (scripts/install-deps.sh elevates only the apt-get calls).
# BUILD_DIR (default: build) and JOBS (default: nproc) can be set in the environment.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
mode="${1:-test}"
build_dir="${BUILD_DIR:-build}"
jobs="${JOBS:-$(nproc)}"

./scripts/install-deps.sh
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j"$jobs"

case "$mode" in
  test)
    cd "$build_dir"
    ctest --output-on-failure --timeout 1200 -j1
    ;;
  demo)
    ./scripts/demo.sh "$build_dir"
    ;;
  *)
    echo "usage: $0 demo|test" >&2
    exit 2
    ;;
esac
