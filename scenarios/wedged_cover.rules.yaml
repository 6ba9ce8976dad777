# wedged_cover in the symbolic backend: the heavy cover comes off the cup only under a
# push both steep (100-140 deg) and long (0.20-0.27 m); any other push leaves it where it
# is.  The first rule that matches decides; the light original cover follows the default
# kinematics (no rule matches it).
push:
  - when: {target.mass: ">= 3", orientation: [">= 100 deg", "<= 140 deg"], movement_magnitude: [">= 0.2 m", "<= 0.27 m"]}
    then: default
  - when: {target.mass: ">= 3"}
    then: stuck
