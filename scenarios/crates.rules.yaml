# The crates scenarios in the symbolic backend.  Under `anchored` (anchored_crate.cps) the crate is 200 kg and grips
# the table: PyBullet's contact physics holds it still under any push or stroke of the arm;
# here that is declared.  The first rule that matches decides.
push:
  - when: {target.mass: ">= 100"}
    then: stuck
motion:
  - when: {target.mass: ">= 100"}
    then: stuck
