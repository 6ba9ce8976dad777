# Issue 23, new controllers: throw a lever that stands turned a quarter turn, so its
# pivot tilts the stick only to the side, seen from the arm's base.  The one controller
# the robot knows for a lever, a pull, hooks the grip and drags it toward the robot
# (and up, at any angle to 60 deg), along the pivot's axis, which tilts nothing: no variant tilts
# it.  A stroke of the fingertips across the line at the grip's height does; physics
# decides whether it does.  In PyBullet a fast long pull (20 cm/s, 0.2 m) does throw
# it: the hooked grip, dragged across the pivot's plane, jerks the soft-sprung stick
# sideways past 0.3 rad (a run of the informed strategy learned `throw_lever_rate_20`
# at NOE 1).  Here no variant works only in the symbolic backend's kinematics.
scenario sideways_lever
use gadgets

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity lever1 : toggle lever()  static  at (0.45, 0.0)  friction 1.0  color orange

goal thrown(lever1)

novelty turned "the lever stands turned a quarter turn: its stick tilts only to the side" {
  lever1.yaw = 90 deg
}
