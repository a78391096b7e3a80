#!/usr/bin/env bash
# The main job: the most end-to-end run the project has today.
#  1. The contact-implicit MPC pushes a door (stiffness 5 N m/rad, target 0.5 rad) with the arm end-effector,
#     in closed loop against the planner's own model (`alma plan`), writing CSV, metrics.json and PNG plots.
#  2. The Bullet world with ALMA C next to the door runs for 2 s through the sim + joint-driver components.
#  3. The full stack in Bullet: `alma scenario run door_push_arm` (sim + joint driver | estimator + planner + WBC
#     over DDS, lockstep), its result table, metrics.json and plots. The demo exits with its result: 0 when the
#     true door angle ends within 0.1 rad of the target and the open-loop estimate within 15 % of the truth.
set -euo pipefail
build_dir="${1:-build}"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
alma="$build_dir/bin/alma"
out="${ALMA_DEMO_OUT:-out/door_push}"
echo "== alma plan door_push_arm --set objects.door.stiffness=5 --out $out"
"$alma" plan door_push_arm --set objects.door.stiffness=5 --out "$out"
echo "plots: $(ls "$out"/*.png 2>/dev/null | tr '\n' ' ')"
if [ -f config/worlds/alma_c_door.yaml ]; then
  echo "== alma sim config/worlds/alma_c_door.yaml --lockstep --duration 2"
  "$alma" sim config/worlds/alma_c_door.yaml --lockstep --duration 2
fi
echo "== alma scenario run door_push_arm --set objects.door.stiffness=5 --out ${out}_stack"
set +e
"$alma" scenario run door_push_arm --set objects.door.stiffness=5 --out "${out}_stack" --quiet
rc=$?
set -e
if [ "$rc" -gt 1 ]; then
  echo "alma scenario run failed (exit $rc)" >&2
  exit "$rc"
fi
echo "full-stack plots: $(ls "${out}_stack"/*.png 2>/dev/null | tr '\n' ' ')"
if [ "$rc" -eq 0 ]; then
  echo "full-stack door push: SUCCESS"
else
  echo "full-stack door push: criteria not met" >&2
  exit 1
fi
