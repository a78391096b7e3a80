#!/usr/bin/env bash
# The secured stack still closes the door-push loop: config/launch/closed_loop_door_secure.yaml (simulator process
# as `joint_driver`, control process as `wbc`) with a fresh security directory; the door (read by an `operator`
# identity from the simulator's truth) must have opened by at least MIN_ANGLE rad; the launch exits cleanly.
#   usage: closed_loop_secure_test.sh <alma executable> <source dir> [seconds] [min angle]
set -euo pipefail
alma="$1"
src="$2"
seconds="${3:-20}"
min_angle="${4:-0.15}"
work="$(mktemp -d /tmp/alma_closed_loop_secure.XXXXXX)"
launch_pid=""
cleanup() {
  if [ -n "$launch_pid" ] && kill -0 "$launch_pid" 2>/dev/null; then kill -TERM "$launch_pid"; wait "$launch_pid" || true; fi
  rm -rf "$work"
}
trap cleanup EXIT
export ALMA_DOMAIN_ID=$((20 + $$ % 200))
"$alma" security init --out "$work/security" > /dev/null
export ALMA_SECURITY_DIR="$work/security"
"$alma" launch "$src/config/launch/closed_loop_door_secure.yaml" --duration "$seconds" > "$work/launch.log" 2>&1 &
launch_pid=$!
sleep $((seconds - 4))
ALMA_SECURITY_IDENTITY=operator "$alma" topic echo /alma/sim/truth/objects -n 1 --timeout 10 --json-lines \
  > "$work/door.json" 2> "$work/echo.log" || { echo "FAIL: no ObjectState from the secured simulator"; cat "$work/echo.log" "$work/launch.log"; exit 1; }
rc=0
wait "$launch_pid" || rc=$?
launch_pid=""
[ "$rc" -eq 0 ] || { echo "FAIL: secured closed loop exited $rc"; tail -20 "$work/launch.log"; exit 1; }
python3 - "$work/door.json" "$min_angle" <<'PY'
import json, sys
m = json.loads(open(sys.argv[1]).readline())
q = abs(m["objects"][0]["q"][0])
print(f"door angle after the secured closed loop: {q:.3f} rad (sim time {m['header']['stamp_ns'] / 1e9:.2f} s)")
sys.exit(0 if q >= float(sys.argv[2]) else 1)
PY
echo PASS
