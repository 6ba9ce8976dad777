# Issue 23, a control: a world where a variant of the known push suffices, so the
# motion search must not start.  The push travels 30 % of what it is told; a longer
# one slides the crate onto its place, as in the original world.
scenario crate_short_push
use crates

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_b = (0.55, 0.00)
location loc_c = (0.55, -0.12)

entity crate : item box(0.12, 0.12, 0.05)  mass 0.5  friction 0.3  at loc_a  color orange

goal at(crate, loc_b)

novelty short_push "the push travels 30 % of what it is told: a longer push suffices" {
  controller slide.movement_magnitude *= 0.3
}
