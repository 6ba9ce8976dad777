# Issue 23, new controllers: throw a lever that stands turned half a turn, so its stick
# tilts its way (past 0.3 rad) only away from the arm's base.  The one controller the
# robot knows for a lever, a pull, hooks the grip and drags it toward the robot (and up,
# at any angle to 60 deg): against the way it must go, so no variant throws it.  A
# stroke of the fingertips from the near side at the grip's height pushes it away;
# physics decides whether it does.  The pivot has a damper (0.5 Nms/rad): without it
# a fast long pull (20 or 12 cm/s, 0.2 m) jerked the soft-sprung stick past 0.3 rad
# as it sprang back (PyBullet; with it, 8-20 cm/s pulls of 0.14-0.2 m do not).
scenario reversed_lever
use gadgets

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity lever1 : toggle lever()  static  at (0.45, 0.0)  friction 1.0  color orange  joint pivot { damping 0.5 Nms/rad }

goal thrown(lever1)

novelty reversed "the lever stands turned half a turn: its stick tilts the other way" {
  lever1.yaw = 180 deg
}
