# Issue 23, a control no motion solves: the crate is 200 kg and grips the table, so
# neither a push nor any stroke of the arm moves it (PyBullet's contact physics; the
# symbolic backend declares it in crates.rules.yaml).  The motion search must end
# unsolved within its budget and say why.
scenario anchored_crate
use crates

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_b = (0.55, 0.00)
location loc_c = (0.55, -0.12)

entity crate : item box(0.12, 0.12, 0.05)  mass 0.5  friction 0.3  at loc_a  color orange

goal at(crate, loc_b)

novelty anchored "the crate is 200 kg and grips the table: nothing the arm does moves it" {
  crate.mass = 200
  crate.friction = 5
}
