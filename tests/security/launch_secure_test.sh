#!/usr/bin/env bash
# `alma security init` + `alma launch` with transport.security: the secured talker/listener demo runs (the
# listener fails the launch if it starves), and a process whose identity may not publish a protected topic
# (planner -> /alma/joint_state) fails at configure with the access-control refusal.
#   usage: launch_secure_test.sh <alma executable> <source dir>
set -euo pipefail
alma="$1"
src="$2"
work="$(mktemp -d /tmp/alma_launch_secure.XXXXXX)"
trap 'rm -rf "$work"' EXIT
export ALMA_DOMAIN_ID=$((20 + $$ % 200))
unset ALMA_SECURITY_DIR ALMA_SECURITY_IDENTITY

"$alma" security init --out "$work/alma_security" > "$work/init.log"
grep -q "joint_driver/" "$work/init.log"
if "$alma" security init --out "$work/alma_security" 2> "$work/again.log"; then
  echo "FAIL: security init overwrote an existing CA without --force"; exit 1
fi
grep -q -- "--force" "$work/again.log"

cp "$src/config/security/secure_demo.launch.yaml" "$work/"
echo "== secured demo (operator talker, recorder listener)"
"$alma" launch "$work/secure_demo.launch.yaml" --duration 8

echo "== a missing identity is refused before anything starts"
sed 's/identity: recorder/identity: nobody/' "$work/secure_demo.launch.yaml" > "$work/bad_identity.yaml"
if "$alma" launch "$work/bad_identity.yaml" --check > "$work/bad_identity.log" 2>&1; then
  echo "FAIL: unknown identity accepted"; exit 1
fi
grep -q "no identity 'nobody'" "$work/bad_identity.log" || { cat "$work/bad_identity.log"; exit 1; }

echo "== planner may not publish /alma/joint_state"
sed 's|identity: operator|identity: planner|; s|topic: /alma/demo/joint_state}}$|topic: /alma/joint_state}}|' \
  "$work/secure_demo.launch.yaml" > "$work/forbidden.yaml"
grep -q "identity: planner" "$work/forbidden.yaml"
grep -q "rate_hz: 500, topic: /alma/joint_state" "$work/forbidden.yaml"
if "$alma" launch "$work/forbidden.yaml" --duration 8 > "$work/forbidden.log" 2>&1; then
  echo "FAIL: the planner identity published JointState"; cat "$work/forbidden.log"; exit 1
fi
grep -q "could not create a writer on '/alma/joint_state'" "$work/forbidden.log" || { cat "$work/forbidden.log"; exit 1; }
echo PASS
