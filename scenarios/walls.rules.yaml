# The walls scenarios in the symbolic backend (crates_by_walls.cps).  A crate that rubs on
# a wall (a friction the camera cannot see) stalls a push away from the robot, which drives
# it along the wall; a push toward the robot pulls it clear.  The first rule that matches decides.
push:
  - when: {target.friction: ">= 1.5", orientation: "< 90 deg"}
    then: stuck
