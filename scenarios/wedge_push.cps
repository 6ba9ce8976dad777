# Library, an object property of a body read from a file: a wedge (scenarios/wedge.obj,
# 8 x 8 x 6 cm, its vertical face toward the robot, its slope away from it).
# Original: a 0.5 kg wedge; the default push takes it off loc_a.
# Novelty: an 8 kg wedge with friction 1.5: pushed away from the robot the arm stalls
# (the wrist saturates, as with heavy_cover's cover); pushed toward it, over the slope,
# it gives.
scenario wedge_push
use kitchen

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.50, 0.00)

entity wedge : item asset("wedge.obj")  mass 0.5  friction 0.6  at loc_a  color orange

goal not at(wedge, loc_a)

novelty leaden "the wedge is cast in lead: sixteen times heavier and grippier" {
  wedge.mass = 8.0
  wedge.friction = 1.5
}
