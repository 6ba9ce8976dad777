# Library, a surface novelty (issue 27): a patch of ice on the table, in the crate's way.
# Original: the default push (5 cm/s) slides the crate 10 cm onto loc_b and it stops there.
# Novelty: a region of the table top with friction 0.005: the crate, pushed onto it at the
# same speed, slides on past loc_b (v^2 / (2 mu g), mu the patch's times the crate's) and
# misses it; a slower push stops on the mark.
scenario icy_patch
use crates

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.00)
location loc_b = (0.55, 0.00)
location loc_c = (0.55, -0.12)

entity crate : item box(0.12, 0.12, 0.05)  mass 0.5  friction 0.3  at loc_a  color orange

goal at(crate, loc_b)

novelty icy "a patch of ice where the crate stops: the same push slides it past the mark" {
  region ice = (0.52, -0.10) .. (0.64, 0.10) friction 0.005
}
