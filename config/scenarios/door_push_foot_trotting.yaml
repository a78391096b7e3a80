# Foot manipulation while trotting (thesis figs. 3.6, 3.7 (a)-(c)): the left-front foot pushes the low spring door
# while the robot keeps trotting in place. The foot carries two forces (2.3.2): the gait's ground force on the
# trot's schedule (multi-phase) and the manipulation force on the door (contact-implicit), decoupled.
extends: door_push_paw_up_foot
description: Push a low spring door with the left-front foot while trotting in place
set:
  - planner.gait=trot
  - planner.gait_lead_in=1.0
