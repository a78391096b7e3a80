#!/usr/bin/env bash
# `alma model info|check` as a user runs them: acceptance output, exit codes on pass, failure and bad input.
set -u
alma="$1"
src="$2"
urdf="$src/config/robot/alma_c.urdf"
fail=0
check() {  # check <description> <condition-exit-code>
  if [ "$2" -eq 0 ]; then echo "ok: $1"; else echo "FAILED: $1"; fail=1; fi
}
out="$("$alma" model info "$urdf")"; rc=$?
check "info exits 0" $rc
echo "$out" | grep -q "actuated joints 18"; check "info shows 18 actuated joints" $?
echo "$out" | grep -q "floating"; check "info shows a floating base" $?
echo "$out" | grep -q "contact frames (6): LF_FOOT RF_FOOT LH_FOOT RH_FOOT ARM_EE ARM_ELBOW"; check "info lists the six contact frames" $?
echo "$out" | grep -q "total mass: 56.800 kg"; check "info shows the total mass" $?
echo "$out" | grep -q "LF_HAA .*-0.720,   0.490.*7.50.*80.0"; check "info shows joint limits" $?
"$alma" model info "$urdf" --contacts LF_FOOT,ARM_HAND > /dev/null 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "frame 'ARM_HAND' not found" err.txt; check "info rejects an unknown contact frame (exit 2)" $?
"$alma" model check "$urdf" --samples 200; rc=$?
check "check passes on ALMA C (exit 0)" $rc
"$alma" model check "$urdf" --samples 5 --tolerance 1e-30 > /dev/null; rc=$?
[ $rc -eq 1 ]; check "check exits 1 above the tolerance" $?
"$alma" model check "$src/components/model/test/data/bad_no_inertia.urdf" > /dev/null 2> err.txt; rc=$?
[ $rc -eq 2 ] && grep -q "bad_no_inertia.urdf: link 'UPPER'" err.txt; check "check reports bad input (exit 2)" $?
"$alma" model check "$src/components/model/test/data/serial_arm.urdf" --fixed-base --samples 100 --json > check.json; rc=$?
check "check passes on the serial arm (fixed base)" $rc
grep -q '"passed": true' check.json; check "check --json says passed" $?
anymal="$src/../shared/data/anymal_c/anymal.urdf"
if [ -f "$anymal" ]; then
  "$alma" model check "$anymal" --samples 200 > /dev/null 2>&1; check "check passes on the ANYmal C description" $?
  "$alma" model info "$anymal" 2> /dev/null | grep -q "actuated joints 12"; check "info on ANYmal C shows 12 joints" $?
else
  echo "skip: no $anymal (../shared is absent)"
fi
json="$("$alma" bench model --json --batches 3 --calls 20)"; rc=$?
check "bench model --json runs" $rc
for key in robot nq nv kinematics cmm crba rnea planner_node_derivatives; do
  echo "$json" | grep -q "\"$key\""; check "bench JSON has $key" $?
done
rm -f err.txt check.json
if [ $fail -ne 0 ]; then exit 1; fi
echo "all model CLI checks passed"
