# Library, object property: the cover of heavy_cover is now grippy and twice as heavy.
# Original: the default push (rate 7, 0 deg, 0.13 m) takes the 0.5 kg cover off the cup.
# Novelty: friction 3 and 1.5 kg; does the default push still dislodge it?  Physics decides.
scenario sticky_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty sticky "the cover is grippy and three times heavier" {
  cover.friction = 3.0
  cover.mass = 1.5
}
