# Issue 22, a relation between two objects as a lesson's context: four crates alike, two
# walls.  Novelty: the two crates that stand close to a wall rub on it and stall the
# default slide; the two that stand farther from it still slide off.  No crate's own size,
# colour or place tells them apart (one of each pair on either side); the gap to the wall
# does, so the lesson is a predicate invented over the two arguments,
# `predicate learned_close(o: item, w: wall) := distance(o, w) <= 0.1645`.
scenario crates_by_walls
use walls

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

location loc_a = (0.45, 0.25)
location loc_b = (0.55, -0.25)
location loc_c = (0.50, 0.10)
location loc_d = (0.50, -0.10)

entity wall_a  : wall box(0.24, 0.02, 0.10)  static  at (0.50, 0.33)   color grey
entity wall_b  : wall box(0.24, 0.02, 0.10)  static  at (0.50, -0.33)  color grey
entity crate_a : item box(0.06, 0.06, 0.05)  mass 0.3  friction 0.5  at loc_a  color orange
entity crate_b : item box(0.06, 0.06, 0.05)  mass 0.3  friction 0.5  at loc_b  color orange
entity crate_c : item box(0.06, 0.06, 0.05)  mass 0.3  friction 0.5  at loc_c  color orange
entity crate_d : item box(0.06, 0.06, 0.05)  mass 0.3  friction 0.5  at loc_d  color orange

goal off(crate_a, loc_a) and off(crate_b, loc_b) and off(crate_c, loc_c) and off(crate_d, loc_d)

novelty rubbing "the two crates close to a wall rub on it: a push away from the robot stalls them" {
  crate_a.friction = 2.0
  crate_b.friction = 2.0
}
