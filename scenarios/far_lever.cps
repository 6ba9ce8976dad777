# Issue 23, tool use on a lever: reversed_lever's lever, turned half a turn (its stick tilts
# its way only away from the arm's base), stands at the far edge of the table, 0.86 m from
# the arm's base, beyond its reach, and a stick lies on the table.  The pull, the one controller the robot knows for a lever, cannot
# get there whatever its settings; the bare stroke cannot either.  A sweep (the motion skill
# with the stick as its instrument) can bring the stick's far end against the lever's stick
# and push it away; physics decides whether it stays in the grasp and throws the lever.
scenario far_lever
use gadgets

robot panda at (0.0, 0.0)
table at (0.55, 0.0) size (0.9, 0.9) height 0.625 friction 0.5

entity lever1 : toggle lever()                static  at (0.45, 0.25)  friction 1.0  color orange  joint pivot { damping 0.5 Nms/rad }
entity stick1 : stick  box(0.30, 0.02, 0.02)  mass 0.05  friction 1.0  at (0.55, 0.0)  color brown

goal thrown(lever1)

novelty far "the lever stands turned half a turn at the far edge of the table, beyond the arm's reach" {
  lever1.at = (0.86, 0.0)
  lever1.yaw = 180 deg
}
