# Library, a new object: a wall behind the cup.
# Original: the default push (away from the robot) takes the cover off the cup.
# Novelty: a fixed wall stands just beyond the cup, so a push away from the robot
# drives the cover into it and leaves it over the cup; a push toward the robot does not.
scenario walled_cup
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity cup   : container cylinder(r=0.035, h=0.08)  static  friction 1.0  at loc_a  color blue
entity cover : lid       box(0.09, 0.07, 0.02)      mass 0.5  friction 0.5  on cup  color green

goal not at(cover, loc_a)

novelty walled "a fixed wall now stands just beyond the cup" {
  add entity wall : item box(0.03, 0.30, 0.12)  static  at (0.57, 0.0)  color grey
}
