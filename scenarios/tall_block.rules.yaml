# tall_block in the symbolic backend.  A push of 0.2 m or more throws a light block off
# the table; a heavy (>= 2 kg) block stays put under anything shorter and slides under
# a long push.  The first rule that matches decides.
push:
  - when: {target.mass: "< 2", movement_magnitude: ">= 0.2 m"}
    then: fall
  - when: {target.mass: ">= 2", movement_magnitude: "< 0.2 m"}
    then: stuck
