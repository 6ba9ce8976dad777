# Symbolic-backend outcomes of a light, slippery cover (PHYSICS-NOTES, fact 2): a push away from
# the robot sends it off the table to the floor, whatever the rate or magnitude; a push toward
# the robot (theta near 180) keeps it on the table.  Used by light_cover, two_lids and two_novelties.
push:
  - when: {target.mass: "< 0.05", target.friction: "< 0.1", orientation: "< 90 deg", movement_magnitude: ">= 0.045 m"}
    then: fall
