# A workshop bench: open the cupboard door.  Novelty: the hinge has seized
# (joint friction 0.2 Nm -> 12 Nm, about 65 N at the tab).  The default pull's
# 20 N per finger lets the tab slide out of the fingers; a firmer grip opens it.
scenario workshop_stiff_door
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity door1  : cupboard door()   static  at (0.50, -0.10)  friction 1.0  color grey
entity lever1 : toggle   lever()  static  at (0.40, 0.20)   friction 1.0  color orange

goal door_open(door1)

novelty seized "the door's hinge has seized: it turns only against 12 Nm" {
  door1.hinge.friction = 12
}
