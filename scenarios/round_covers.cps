# Issue 22, shape kind: a square cover and a round one of the same bounding box on two cups.
# Novelty: the round one is twelve times heavier.  Their boxes are the same, their colour too;
# the camera tells a cylinder from a box: learned_cylinder(o) := shaped(o, cylinder), knowledge
# about this run's evidence (the round one happened to be heavy).
scenario round_covers
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.13)
location loc_b = (0.50, -0.13)

entity cup_a       : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cup_b       : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity round_cover : lid       cylinder(r=0.045, h=0.02)  mass 0.5  friction 0.5  on cup_a  color green
entity cover       : lid       box(0.09, 0.09, 0.02)      mass 0.5  friction 0.5  on cup_b  color green

goal not at(round_cover, loc_a) and not at(cover, loc_b)

novelty heavier "the round cover is twelve times heavier: the default push no longer dislodges it" {
  round_cover.mass = 6.0
  round_cover.friction = 0.7
}
