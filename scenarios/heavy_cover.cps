# Experiment 1 of Gizzi et al.: remove the cover from the cup.
# Original: a 0.5 kg cover; the default push takes it off the cup.
# Novelty: the cover is much heavier and grippier, and the default push
# only nudges it (ORIGINAL.md: 6 kg; PHYSICS-NOTES: stalls at about 8 mm).
scenario heavy_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty heavier "the cover is twelve times heavier: the default push no longer dislodges it" {
  cover.mass = 6.0
  cover.friction = 0.7
}
