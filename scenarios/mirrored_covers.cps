# Issue 22, mixed_covers mirrored: the wide cover on the right-hand cup, the narrow one on the
# left.  Novelty: the wide cover is twelve times heavier.  After look_alike_covers (whose heavy
# twin stood on the left) a campaign may have learned that covers on the left resist the push;
# this world contradicts it, and the lesson is revised: width again, with the heavy twin listed
# by name as the exception nothing perceivable explains (docs/results.md, the campaign).
scenario mirrored_covers
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.13)
location loc_b = (0.50, -0.13)

entity cup_a      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cup_b      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity cover      : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_a  color green
entity wide_cover : lid       box(0.13, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_b  color green

goal not at(cover, loc_a) and not at(wide_cover, loc_b)

novelty heavier "the wide cover is twelve times heavier: the default push no longer dislodges it" {
  wide_cover.mass = 6.0
  wide_cover.friction = 0.7
}
