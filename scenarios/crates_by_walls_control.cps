# Issue 22, the control of crates_by_walls: one crate close to a wall and one far from it
# rub, so nothing between crate and wall (nor in either alone) tells them from the two that
# slide: the lesson must be about those two crates by name, not a relation.
scenario crates_by_walls_control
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

novelty control "one crate close to a wall and one far from it rub: nothing between crate and wall tells" {
  crate_a.friction = 2.0
  crate_d.friction = 2.0
}
