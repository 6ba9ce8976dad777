# What contact physics decides in the kitchen scenarios, declared for the symbolic backend
# (cpsdsl run scenarios/burner.cps --backend symbolic --rules scenarios/kitchen.rules.yaml).
# Each rule restates a measured fact of PHYSICS-NOTES; the conditions read the world model,
# so one table serves every kitchen scenario, its original world and every novelty.
push:
  # Fact 1: a push away from the robot stalls on a heavy cover (the wrist saturates) unless it
  # goes far (magnitude 0.3); a push toward the robot (theta near 180) takes it off the cup.
  - when: {target.mass: ">= 3", orientation: "< 90 deg", movement_magnitude: "< 0.25 m"}
    then: stuck
  # Fact 2: a push away from the robot sends a light, slippery cover off the table to the floor,
  # whatever the rate (it slides off the cup's 8 cm drop); a very short push leaves it on the cup,
  # and a push toward the robot keeps it on the table.
  - when: {target.mass: "< 0.05", target.friction: "< 0.1", orientation: "< 90 deg", movement_magnitude: ">= 0.045 m"}
    then: fall
