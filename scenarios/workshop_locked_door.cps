# An unsolvable control for the early stop (issue 25): the library's cupboard door with its hinge
# chained shut.  No grip, pull or push of any setting turns it, so every variant leaves the door's
# angle -- the margin of door_open -- where it was, and the informed strategy should say so and stop
# rather than search ever finer.
scenario workshop_locked_door
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity door1  : cupboard door()   static  at (0.50, -0.10)  friction 1.0  color grey
entity lever1 : toggle   lever()  static  at (0.40, 0.20)   friction 1.0  color orange

goal door_open(door1)

novelty chained "a chain holds the door shut: its hinge is held closed with up to 1000 Nm" {
  door1.hinge.detent = 1000
}
