#!/usr/bin/env bash
# Second half of install_test.sh (copied out of the source tree before it is hidden): runs the installed tree.
#   usage: run_installed.sh <prefix> <work dir> <full|quick>
set -euo pipefail
prefix="$1"
work="$2"
mode="$3"
mkdir -p "$work/cwd"
cd "$work/cwd"
alma="$prefix/bin/alma"

echo "== alma model info config/robot/alma_c.urdf (relative: resolved in share/alma)"
"$alma" model info config/robot/alma_c.urdf | head -3
echo "== alma model check (default URDF, 20 samples)"
"$alma" model check config/robot/alma_c.urdf --samples 20

echo "== alma launch --check: every installed launch file (its params, worlds, URDFs resolve in share/alma)"
for f in "$prefix"/share/alma/config/launch/*.yaml "$prefix"/share/alma/config/dds/*.yaml; do
  "$alma" launch "$f" --check > "$work/check.log" 2>&1 || { echo "FAIL: $f"; cat "$work/check.log"; exit 1; }
done
echo "== alma launch config/launch/demo_talker_listener.yaml --duration 3"
"$alma" launch config/launch/demo_talker_listener.yaml --duration 3

if [ "$mode" = full ]; then
  echo "== share/alma/scripts/demo.sh $prefix (the README's demo, from the installed tree)"
  ALMA_DEMO_OUT="$work/demo_out" "$prefix/share/alma/scripts/demo.sh" "$prefix"
  [ -s "$work/demo_out/metrics.json" ] || { echo "FAIL: the demo wrote no metrics.json"; exit 1; }
fi

echo "== consumer project: find_package(alma), alma::model + alma::msgs"
cmake -S "$work/consumer" -B "$work/consumer_build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  > "$work/consumer_configure.log" || { cat "$work/consumer_configure.log"; exit 1; }
cmake --build "$work/consumer_build" -j2 > "$work/consumer_build.log" || { cat "$work/consumer_build.log"; exit 1; }
"$work/consumer_build/alma_consumer"
