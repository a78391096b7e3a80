#!/usr/bin/env bash
# Install acceptance test (issue 10, item 1): `cmake --install` into a temporary prefix, move the prefix (the
# installed tree must be relocatable), then run from an empty directory with only the installed tree:
#   alma model info/check, alma launch of a demo launch file, the door-push demo (share/alma/scripts/demo.sh),
#   a consumer CMake project that does find_package(alma) and links alma::model + alma::msgs.
# As root, the source tree is hidden (a private mount namespace with an empty tmpfs over it), which proves that
# nothing reads the source or build tree; otherwise that step runs with the source tree visible (said in the log).
#   usage: install_test.sh <build dir> <source dir> [quick]
# "quick" skips the door-push demo (the planner run).
set -euo pipefail
build="$(cd "$1" && pwd)"
src="$(cd "$2" && pwd)"
mode="${3:-full}"
work="$(mktemp -d /tmp/alma_install_test.XXXXXX)"
trap 'rm -rf "$work"' EXIT

echo "== cmake --install $build --prefix $work/stage"
cmake --install "$build" --prefix "$work/stage" > "$work/install.log"
mv "$work/stage" "$work/prefix"   # relocated: nothing may depend on the prefix given at install time
prefix="$work/prefix"
for f in bin/alma share/alma/config/robot/alma_c.urdf share/alma/idl/JointState.idl share/alma/scripts/demo.sh \
         include/alma/model/model.hpp include/alma/msg/JointState.h lib/cmake/alma/almaConfig.cmake \
         lib/cmake/alma/almaTargets.cmake; do
  [ -e "$prefix/$f" ] || { echo "FAIL: $f is not installed"; exit 1; }
done
cp "$src/tests/deploy/run_installed.sh" "$work/"
cp -r "$src/tests/deploy/consumer" "$work/consumer"

export ALMA_DOMAIN_ID=$((20 + $$ % 200))
unset ALMA_DATA_DIR ALMA_CONFIG_DIR
if [ "$(id -u)" -eq 0 ] && unshare -m --propagation private true 2>/dev/null; then
  echo "== source tree $src hidden (private mount namespace, tmpfs over it)"
  unshare -m --propagation private bash -c \
    "mount -t tmpfs -o size=1m alma_hidden '$src' && [ ! -e '$src/CMakeLists.txt' ] && bash '$work/run_installed.sh' '$prefix' '$work' '$mode'"
else
  echo "== NOTE: not root or no mount namespaces: the source tree stays visible (relocated prefix, empty cwd)"
  bash "$work/run_installed.sh" "$prefix" "$work" "$mode"
fi
echo "PASS"
