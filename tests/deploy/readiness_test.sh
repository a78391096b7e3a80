#!/usr/bin/env bash
# The readiness check of the systemd units (config/systemd): `alma component wait-active` returns 0 once every
# named component reports Active, 1 (naming what is missing) on timeout; `alma launch` stops cleanly on SIGTERM
# (what systemd sends). Also checks that the units call only commands that exist.
#   usage: readiness_test.sh <alma executable> <source dir>
set -euo pipefail
alma="$1"
src="$2"
work="$(mktemp -d /tmp/alma_readiness.XXXXXX)"
launch_pid=""
cleanup() {
  if [ -n "$launch_pid" ] && kill -0 "$launch_pid" 2>/dev/null; then kill -TERM "$launch_pid"; wait "$launch_pid" || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
export ALMA_DOMAIN_ID=$((20 + $$ % 200))

for unit in alma-control.service alma-actuators.service; do
  f="$src/config/systemd/$unit"
  grep -q 'component wait-active \$ALMA_WAIT_COMPONENTS' "$f" || { echo "FAIL: $unit has no readiness check"; exit 1; }
done
grep -q '^After=alma-control.service' "$src/config/systemd/alma-actuators.service"
"$alma" component wait-active --help > /dev/null

echo "== nothing running: times out naming the component"
if "$alma" component wait-active talker --timeout 2 2> "$work/none.log"; then echo "FAIL: nothing is running"; exit 1; fi
grep -q "talker (not seen)" "$work/none.log" || { cat "$work/none.log"; exit 1; }

"$alma" launch "$src/config/launch/demo_talker_listener.yaml" > "$work/launch.log" 2>&1 &
launch_pid=$!
echo "== launch running: talker and listener become active"
"$alma" component wait-active talker listener --timeout 60
echo "== one unknown name: exit 1"
if "$alma" component wait-active talker nobody --timeout 3 2> "$work/partial.log"; then echo "FAIL"; exit 1; fi
grep -q "nobody (not seen)" "$work/partial.log" || { cat "$work/partial.log"; exit 1; }
grep -q "talker" "$work/partial.log" && { echo "FAIL: active talker reported missing"; cat "$work/partial.log"; exit 1; }
echo "== SIGTERM (systemctl stop): clean exit"
kill -TERM "$launch_pid"
rc=0
wait "$launch_pid" || rc=$?
launch_pid=""
[ "$rc" -eq 0 ] || { echo "FAIL: alma launch exited $rc on SIGTERM"; cat "$work/launch.log"; exit 1; }
echo PASS
