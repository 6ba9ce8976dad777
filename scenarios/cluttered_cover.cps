# Library, distractors: the heavy cover among other things on the table.
# Original: heavy_cover's 0.5 kg cover and three objects the plan does not need.
# Novelty: the cover is 6 kg (heavy_cover's novelty); the distractors make the
# defocused AEP list longer, but only a push of the cover can help.
scenario cluttered_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

location loc_b = (0.40, 0.25)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5   friction 0.5  on cup            color green
entity mug   : container cylinder(r=0.035, h=0.08)  mass 1.0   friction 1.0  at loc_b          color white
entity block : item      box(0.05, 0.05, 0.05)      mass 0.4   friction 0.6  at (0.45, -0.25)  color yellow
entity cap   : lid       box(0.04, 0.04, 0.015)     mass 0.05  friction 0.5  at (0.58, 0.25)   color orange

goal not at(cover, loc_a)

novelty heavier "the cover is twelve times heavier, among distractors" {
  cover.mass = 6.0
  cover.friction = 0.7
}
