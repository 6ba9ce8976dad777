# Issue 22, colour: two covers of one size and shape on two cups, one red and one green.
# Novelty: the red one is twelve times heavier.  Nothing the camera sees of their boxes tells
# them apart, their colour does: the lesson is learned_looks_red(o) := colored(o, red).  That
# is knowledge about this run's evidence (here the red cover happened to be the heavy one), not
# a law that red covers are heavy; a later world that contradicts it revises it.
scenario painted_covers
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.13)
location loc_b = (0.50, -0.13)

entity cup_a     : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cup_b     : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity red_cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_a  color red
entity cover     : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_b  color green

goal not at(red_cover, loc_a) and not at(cover, loc_b)

novelty heavier "the red cover is twelve times heavier: the default push no longer dislodges it" {
  red_cover.mass = 6.0
  red_cover.friction = 0.7
}
