# Library, place: the mark the cover must leave is painted elsewhere.
# Original: heavy_cover's world; the cover lies at loc_a, and the plan pushes it off.
# Novelty: a `location` moved by a novelty. The mark loc_a is painted 20 cm to the robot's
# left; what stood on it stays where it stood. The robot sees that the cover is no longer at
# loc_a, so it plans nothing: the goal holds before any action (a control for the planner,
# which plans from what is observed, not from what the scenario said).
scenario moved_mark
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty repainted_mark "the mark loc_a is now painted 20 cm to the robot's left: the cover is no longer at it" {
  location loc_a = (0.50, 0.20)
}
