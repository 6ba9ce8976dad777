# Experiment 2 of Gizzi et al.: prepare and cook the cup's contents.
# Novelty: the cover is much lighter and slippery; the default push throws
# it off the table, out of reach, so cover_obj fails five steps later.
scenario light_cover
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)
location loc_c = (0.45, -0.20)

entity cup    : container cylinder(r=0.035, h=0.08)  mass 1.0  friction 1.0  at loc_a  color blue
entity cover  : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup    color green
entity burner : heater    plate(0.12, 0.12)          static  at loc_c  color red

goal cooking(cup)

novelty lighter "the cover is fifteen times lighter and slippery: a push sends it off the table" {
  cover.mass = 0.02
  cover.friction = 0.05
}
