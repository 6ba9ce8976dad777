# Issue 23, a discovery judged by the whole rest of the plan, in contact physics: the
# crate on a mark in a pad's lane (within 20 cm of it) must be pushed off before the cup
# may go onto the pad.  Original: the pad stands aside, no crate in its lane, and the cup
# is put on it.
# Novelty: the push travels a quarter of what it is told (the default moves the crate
# 4.4 cm, short of the 5 cm that clears the lane), and the small pad stands right behind
# the crate, on the line from the arm's base.  Measured in PyBullet (docs/results.md):
# the longest push (0.3 m, 7.5 cm of travel) clears the lane but presses the crate
# against the pad's edge, and the cup set down there later does not rest on the pad;
# a middle one (0.2-0.25 m) clears the lane and leaves room for the cup.
scenario crate_in_lane
use pads

robot panda at (0.0, 0.0)
table at (0.4625, 0.0) size (0.725, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_c = (0.50, -0.25)

entity crate : obstacle box(0.06, 0.06, 0.09)      mass 0.3  friction 0.5  at loc_a  color orange
entity pad   : mat      plate(0.04, 0.04)          static  at loc_c  color red
entity cup   : item     cylinder(r=0.025, h=0.10)  mass 0.2  friction 1.0  at (0.60, 0.20)  color blue

goal on_pad(cup, pad)

novelty short_pad_behind "the push travels a quarter of what it is told, and the pad stands right behind the crate" {
  controller push.movement_magnitude *= 0.25
  pad.at = (0.585, 0.00)
}
