# Library, a control: throw the lever (tilt it past 0.3 rad).  Novelty: its return
# spring is two hundred times stiffer (0.5 -> 100 Nm/rad: 30 Nm, about 200 N at the
# grip, at 0.3 rad).  The pull hooks the round grip between the fingers; against the
# stiff spring the grip slips out of the hook at a tilt the spring sets (measured:
# 0.15-0.22 rad, whatever the rate, angle, grip or length of the pull), so no
# variant throws it.  Physics decides: nothing here says the lever cannot move.
scenario workshop_stiff_lever
use workshop

robot panda at (0.0, 0.0)
table at (0.375, 0.0) size (0.55, 0.9) height 0.625 friction 0.5

entity lever1  : toggle  lever()   static  at (0.45, 0.0)    friction 1.0  color orange
entity drawer1 : cabinet drawer()  static  at (0.45, -0.25)  friction 1.0  color brown

goal thrown(lever1)

novelty stiff "the lever's return spring is two hundred times stiffer: 100 Nm/rad" {
  lever1.pivot.spring = 100
}
