# The multi-phase baseline of the ball throw (thesis 3.4.2, fig. 3.10 (a), (b)): the same task, but the gripper's
# switch from closed to open contact is prescribed at `planner.switch_time` instead of chosen by the relaxed
# complementarity. The thesis runs 0.1 s and 0.7 s and reports that with such a switch "the final position of the
# load ends up far away from the target position" (against 0.829 s chosen by CIO, on target). The suite runs both:
#   alma scenario run ball_throw_multi_phase --set planner.switch_time=0.1   (or 0.7)
# The criteria state that claim (a miss by more than CIO's 0.15 m tolerance); they are not tuned to pass: a
# baseline that lands on target fails them, and the comparison of fig. 3.10 is then not reproduced.
extends: ball_throw
description: Ball throw with the multi-phase baseline (switch time prescribed, default 0.1 s)
set:
  - planner.contact_model=multi_phase
  - planner.switch_time=0.1
criteria:
  - {name: landing_error_m, metric: landing_error, object: ball, threshold: 0.15, at_least: true}
run:
  sim:
    estimator: ground_truth
    criteria:
      - {name: landing_miss_m, metric: landing_error, object: ball, threshold: 0.15, at_least: true}
      - {name: base_height_min_m, metric: base_height_min, threshold: 0.3, at_least: true}
