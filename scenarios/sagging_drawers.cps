# Three drawers: look into each, then empty each.  Novelty: the left and right drawers are
# replaced by grey ones whose runners are badly gummed (slide damping 0 -> 20), so the default
# look_in, a 4 cm pull, does not break them loose; a longer pull does, and leaves the drawer
# far out, where it sags on its runners and the default pull_out's 20 N grip slips off the
# tab.  Whether pull_out works depends on how far out a drawer stands, a joint position that
# an earlier step sets and no predicate says: `looked_in` holds of every drawer either way
# (symbolic: scenarios/drawers.rules.yaml).
scenario sagging_drawers
use drawers

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity left   : cabinet drawer()  static  at (0.50, 0.25)   friction 1.0  color brown
entity middle : cabinet drawer()  static  at (0.50, 0.0)    friction 1.0  color brown
entity right  : cabinet drawer()  static  at (0.50, -0.25)  friction 1.0  color brown

goal looked_in(left) and looked_in(middle) and looked_in(right) and emptied(left) and emptied(middle) and emptied(right)

novelty gummed "grey drawers with badly gummed runners on the left and right: a short pull does not break them loose" {
  left.slide.damping = 20
  left.color = grey
  right.slide.damping = 20
  right.color = grey
}
