# Library, a table novelty: the table is shorter.
# Original: the default push takes the 0.3 kg cover off the cup; it lands on the table,
# 15 cm from the far edge, and stays there, in reach.
# Novelty: the table top ends 5 cm beyond the cup's centre: the pushed cover falls off.
scenario short_table
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup  color green

goal not at(cover, loc_a) and reachable(cover)

novelty short "the table top ends 5 cm beyond the cup" {
  table.size = (0.45, 0.9)
  table.at = (0.325, 0.0)
}
