# Issue 22, a conjunction: three covers on three cups: a wide red one, a wide green one and a
# narrow red one.  Novelty: the wide red one is twelve times heavier.  No one feature separates
# it from the two that still come off with the default push (one is as wide, the other as red),
# two do: learned_wide_and_looks_red(o) := size_x(o) >= 0.11 and colored(o, red).
scenario three_covers
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.2)
location loc_b = (0.50, 0.0)
location loc_c = (0.50, -0.2)

entity cup_a     : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cup_b     : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_b  color blue
entity cup_c     : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_c  color blue
entity heavy_lid : lid       box(0.13, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_a  color red
entity green_lid : lid       box(0.13, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_b  color green
entity small_lid : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup_c  color red

goal not at(heavy_lid, loc_a) and not at(green_lid, loc_b) and not at(small_lid, loc_c)

novelty heavier "the wide red cover is twelve times heavier: the default push no longer dislodges it" {
  heavy_lid.mass = 6.0
  heavy_lid.friction = 0.7
}
