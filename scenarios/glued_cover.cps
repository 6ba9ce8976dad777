# Library, an unsolvable control (object property): the cover is glued down.
# A 500 kg cover with friction 50: no push, from any side, at any speed, moves it.
# The agent must spend its budget, end with exit 1 and leave a complete run directory.
scenario glued_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty glued "the cover is glued to the cup" {
  cover.mass = 500
  cover.friction = 50
}
