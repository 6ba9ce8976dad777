# narrow_window in the symbolic backend: the light, slippery cover stays on the cup after a
# push shorter than 0.045 m (PHYSICS-NOTES fact 2), comes to rest on the table beside the cup
# after one of 0.14-0.16 m (a band between grid values, as PyBullet shows such bands), and
# slides off the table after any other.  The first rule that matches decides.
push:
  - when: {target.mass: "< 0.05", movement_magnitude: "< 0.045 m"}
    then: stuck
  - when: {target.mass: "< 0.05", movement_magnitude: [">= 0.14 m", "<= 0.16 m"]}
    then: travel
    factor: 0.5
  - when: {target.mass: "< 0.05", target.friction: "< 0.1"}
    then: fall
