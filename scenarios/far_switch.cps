# Issue 23, tool use: a switch beyond the arm's reach, and a stick lying on the table.
# Pressing the switch (straight down on its plunger, the one controller the robot knows
# for it) cannot get there, whatever its settings: the switch stands 0.93 m from the
# arm's base.  The stick, grasped by its near end, is 0.27 m of extra reach; a poke
# (the motion skill with the stick as its instrument, shaped by a search from the
# failure state) brings its far end down on the plunger.  Physics decides whether the
# stick stays in the grasp and whether the plunger goes in.
scenario far_switch
use gadgets

robot panda at (0.0, 0.0)
table at (0.55, 0.0) size (0.9, 0.9) height 0.625 friction 0.5

entity switch1 : switch button(0.05)           static  at (0.50, 0.25)  friction 1.0  color red
entity stick1  : stick  box(0.30, 0.02, 0.02)  mass 0.05  friction 1.0  at (0.55, 0.0)  color brown

goal pressed(switch1)

novelty far "the switch stands at the far edge of the table, beyond the arm's reach" {
  switch1.at = (0.93, 0.0)
}
