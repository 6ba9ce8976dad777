# Issue 23, the control of crate_in_lane (PyBullet): the same crate and the same short
# push, but the pad stands aside, off the line from the arm's base (yet within 20 cm of the
# crate's mark, so the lane must still be cleared), and the cup is too
# heavy to lift.  The long push that clears the lane is harmless here, and put_on fails
# later for a reason of its own (the cup slips out of the grasp).  Run again without the
# push, put_on fails all the same, so the failure must not be blamed on the push.
scenario crate_aside
use pads

robot panda at (0.0, 0.0)
table at (0.4625, 0.0) size (0.725, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)

entity crate : obstacle box(0.06, 0.06, 0.09)      mass 0.3  friction 0.5  at loc_a  color orange
entity pad   : mat      plate(0.04, 0.04)          static  at (0.50, -0.18)  color red
entity cup   : item     cylinder(r=0.025, h=0.10)  mass 0.2  friction 1.0  at (0.60, 0.20)  color blue

goal on_pad(cup, pad)

novelty short_heavy_cup "the push travels a quarter of what it is told, and the cup is too heavy to lift" {
  controller push.movement_magnitude *= 0.25
  cup.mass = 8.0
}
