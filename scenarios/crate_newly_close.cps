# Issue 22, crates_by_walls' relation on a pair never seen: crate_c, moved close to the
# first wall, rubs on it like the two crates already close to a wall.  Run with
# crates_by_walls' knowledge, `learned_close` must recognise it (a fact about crate_a and
# crate_b alone would send it to the default slide, which stalls).
scenario crate_newly_close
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

novelty new_close "crate_c, moved close to the first wall, rubs on it, as do the two close crates" {
  location loc_c = (0.57, 0.26)
  crate_c.at = loc_c
  crate_a.friction = 2.0
  crate_b.friction = 2.0
  crate_c.friction = 2.0
}
