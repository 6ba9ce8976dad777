# Issue 23, new controllers: throw a lever that stands turned a quarter turn, so its
# pivot tilts the stick only to the side, seen from the arm's base.  The one controller
# the robot knows for a lever, a pull, hooks the grip and drags it toward the robot
# (and up, at any angle to 60 deg), across the pivot's axis of nothing: no variant tilts
# it.  A stroke of the fingertips across the line at the grip's height does; physics
# decides whether it does.
scenario sideways_lever
use gadgets

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity lever1 : toggle lever() static at (0.45, 0.0) friction 1.0 color orange

goal thrown(lever1)

novelty turned "the lever stands turned a quarter turn: its stick tilts only to the side" {
  lever1.yaw = 90 deg
}
