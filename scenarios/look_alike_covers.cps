# Issue 22, a mixed world the camera cannot tell apart: two covers of the same size and
# colour on two cups.  Novelty: one of them is twelve times heavier.  Nothing perceivable
# separates it from its twin, so what the learner writes is a fact about that object,
# learned_resists_push(heavy_twin), not a predicate about a kind of cover.
scenario look_alike_covers
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.13)
location loc_b = (0.50, -0.13)

entity cup_a      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cup_b      : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity heavy_twin : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_a  color green
entity cover      : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_b  color green

goal not at(heavy_twin, loc_a) and not at(cover, loc_b)

novelty heavier "one of the two look-alike covers is twelve times heavier" {
  heavy_twin.mass = 6.0
  heavy_twin.friction = 0.7
}
