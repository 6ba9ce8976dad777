# Issue 23, new controllers: slide a crate onto a place.  The one controller the
# robot knows, a push, drives along the line from the arm's base through the
# crate (toward it or away, at any angle from above), so a crate standing
# beside the place, across that line, cannot be pushed onto it by any variant.
# A stroke of the fingertips across the line (the `motion` skill, shaped by a
# search from the failure state) slides it there; physics decides whether it does.
scenario sideways_crate
use crates

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_b = (0.55, 0.00)
location loc_c = (0.55, -0.12)

entity crate : item box(0.12, 0.12, 0.05)  mass 0.5  friction 0.3  at loc_a  color orange

goal at(crate, loc_b)

novelty aside "the crate stands beside the place, across the line from the arm's base" {
  crate.at = loc_c
}
