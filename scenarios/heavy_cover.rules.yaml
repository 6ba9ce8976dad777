# Symbolic-backend outcomes of heavy_cover (cpsdsl run scenarios/heavy_cover.cps --backend symbolic
# --rules scenarios/heavy_cover.rules.yaml), after what PyBullet shows (PHYSICS-NOTES, fact 1):
# a push away from the robot stalls on a heavy cover -- the wrist saturates -- unless it goes far
# (magnitude 0.3); a push toward the robot (theta near 180) takes it off the cup.
push:
  - when: {target.mass: ">= 3", orientation: "< 90 deg", movement_magnitude: "< 0.25 m"}
    then: stuck
