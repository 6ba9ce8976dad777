# Three look-alike drawers: look into the left and right ones, then empty all three.
# Novelty: the cabinet's runners are gummed (slide damping 0 -> 5), so a drawer left
# ajar binds and the default pull's 20 N grip slips off its tab; a drawer still shut
# comes out as before.  Whether the default pull works depends on a joint position
# that the plan's own look_in sets (symbolic: scenarios/drawers.rules.yaml).
scenario ajar_drawers
use drawers

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity left   : cabinet drawer()  static  at (0.50, 0.25)   friction 1.0  color brown
entity middle : cabinet drawer()  static  at (0.50, 0.0)    friction 1.0  color brown
entity right  : cabinet drawer()  static  at (0.50, -0.25)  friction 1.0  color brown

goal looked_in(left) and looked_in(right) and emptied(left) and emptied(middle) and emptied(right)

novelty gummed "the cabinet's runners are gummed: a drawer left ajar binds on them" {
  left.slide.damping = 5
  middle.slide.damping = 5
  right.slide.damping = 5
}
