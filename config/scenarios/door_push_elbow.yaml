# Door push with the elbow (thesis fig. 3.1): the only manipulation contact point is ARM_ELBOW, the end of the
# upper arm; the door is closer than in door_push_arm, within the elbow's reach.
extends: door_push_arm
description: Push the door to 0.5 rad with the elbow, legs in stance
set:
  - planner.contacts=[ARM_ELBOW]
  - objects.door.hinge_position=[0.55,-0.3,0.0]
