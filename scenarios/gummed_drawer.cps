# The control of ajar_drawers: the same drawers and goal, but the novelty jams the middle
# drawer's runners (friction 2 N -> 70 N), which hold against the default pull wherever
# the drawer stands.  The left and right drawers come out ajar: no joint position causes
# the failure, so no state may be learned (symbolic: scenarios/drawers.rules.yaml).
scenario gummed_drawer
use drawers

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity left   : cabinet drawer()  static  at (0.50, 0.25)   friction 1.0  color brown
entity middle : cabinet drawer()  static  at (0.50, 0.0)    friction 1.0  color brown
entity right  : cabinet drawer()  static  at (0.50, -0.25)  friction 1.0  color brown

goal looked_in(left) and looked_in(right) and emptied(left) and emptied(middle) and emptied(right)

novelty jammed "the middle drawer's runners are jammed: it slides only against 70 N" {
  middle.slide.friction = 70
}
