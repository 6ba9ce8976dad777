# Library, a pose novelty: the cup now stands near the far edge of the table.
# Original: the light cover (0.02 kg, slippery) on a cup 15 cm from the table's edge;
# the default push leaves it on the table... or not -- the goal wants it in reach.
# Novelty: the cup stands 8 cm from the edge: the default push sends the cover to the floor.
scenario near_edge
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

location loc_b = (0.57, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.3  friction 0.5  on cup  color green

goal not at(cover, loc_a) and not at(cover, loc_b) and reachable(cover)

novelty at_the_edge "the cup stands 8 cm from the table's far edge" {
  cup.at = loc_b
}
