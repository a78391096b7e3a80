#!/usr/bin/env bash
# The secured stack still closes the door-push loop: config/launch/closed_loop_door_secure.yaml (simulator process
# as `joint_driver`, control process as `wbc`) with a fresh security directory. The lockstep simulator only advances
# when the joint driver and the control process answer every step through the secured transport, so SIM_TIME
# simulated seconds mean the loop ran closed; an `operator` identity then reads a plan and a joint command (the
# planner and the WBC publish through the access control), and the launch exits cleanly. How well the loop pushes
# the door is issue 6's closed-loop test (tests/closed_loop), not a property of the security layer.
#   usage: closed_loop_secure_test.sh <alma executable> <source dir> [simulated seconds] [unused] [timeout s]
set -euo pipefail
alma="$1"
src="$2"
sim_seconds="${3:-5}"
timeout_s="${5:-200}"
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
"$alma" launch "$src/config/launch/closed_loop_door_secure.yaml" > "$work/launch.log" 2>&1 &
launch_pid=$!
# Lockstep: simulated time advances as fast as the controllers answer; wait for SIM_TIME simulated seconds.
deadline=$((SECONDS + timeout_s))
sim_time=0
while [ "$SECONDS" -lt "$deadline" ]; do
  kill -0 "$launch_pid" 2>/dev/null || { echo "FAIL: the secured closed loop stopped"; tail -20 "$work/launch.log"; exit 1; }
  if ALMA_SECURITY_IDENTITY=operator "$alma" topic echo /alma/sim/truth/objects -n 1 --timeout 10 --json-lines       > "$work/door.json" 2> "$work/echo.log"; then
    sim_time=$(python3 -c 'import json,sys; print(json.loads(open(sys.argv[1]).readline())["header"]["stamp_ns"] // 1000000000)' "$work/door.json")
    [ "$sim_time" -ge "$sim_seconds" ] && break
  fi
  sleep 2
done
[ "$sim_time" -ge "$sim_seconds" ] || { echo "FAIL: simulated time $sim_time s < $sim_seconds s after ${timeout_s} s"; cat "$work/echo.log"; tail -20 "$work/launch.log"; exit 1; }
ALMA_SECURITY_IDENTITY=operator "$alma" topic echo /alma/mpc_plan -n 1 --timeout 20 --json-lines > "$work/plan.json" 2>> "$work/echo.log" ||
  { echo "FAIL: no MpcPlan readable by the operator"; cat "$work/echo.log"; exit 1; }
ALMA_SECURITY_IDENTITY=operator "$alma" topic echo /alma/joint_command -n 1 --timeout 20 --json-lines > "$work/cmd.json" 2>> "$work/echo.log" ||
  { echo "FAIL: no JointCommand readable by the operator"; cat "$work/echo.log"; exit 1; }
kill -TERM "$launch_pid"
rc=0
wait "$launch_pid" || rc=$?
launch_pid=""
[ "$rc" -eq 0 ] || { echo "FAIL: secured closed loop exited $rc on SIGTERM"; tail -20 "$work/launch.log"; exit 1; }
python3 - "$work/door.json" "$work/plan.json" "$work/cmd.json" <<'PY'
import json, sys
door = json.loads(open(sys.argv[1]).readline())
plan = json.loads(open(sys.argv[2]).readline())
cmd = json.loads(open(sys.argv[3]).readline())
q = abs(door["objects"][0]["q"][0])
print(f"secured closed loop: sim time {door['header']['stamp_ns'] / 1e9:.2f} s, door {q:.3f} rad, "
      f"plan with {plan['nodes']} nodes (solver status {plan['solver_status']}), command modes {sorted(set(cmd['mode']))}")
ok = plan["nodes"] > 1 and len(cmd["mode"]) == 18 and all(m in (1, 2) for m in cmd["mode"])
sys.exit(0 if ok else 1)
PY
echo PASS
