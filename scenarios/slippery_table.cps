# Library, a table novelty: the table top becomes slippery.
# Original: the default push takes the 0.3 kg cover off the cup; it lands on the table,
# 15 cm from the far edge, and stays there, in reach.
# Novelty: table friction 0.02 (ice): the pushed cover slides off the far edge, out of
# reach.  The physics of light_cover, from the table instead of the cover.
scenario slippery_table
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup  color green

goal not at(cover, loc_a) and reachable(cover)

novelty slippery "the table top is as slippery as ice" {
  table.friction = 0.02
}
